//! What a darwin dylib is made of, read with goblin, and the contract each slice is held to
//! (spec "Platforms"): the architectures present, exactly the FMI exports of the linux64
//! binary, libSystem as the only dependency, the deployment target of its architecture, a valid
//! ad-hoc code signature on arm64 ([`super::codesign`]), and no import of a C math function
//! whose last bit differs between libm implementations (the kernel has its own sin/cos, pow is
//! the `libm` crate's: README "Bit-identical results").

use super::codesign;
use super::darwin::{DarwinArch, DarwinBinaries};
use super::inspect::elf_exports;
use goblin::mach::load_command::CommandVariant;
use goblin::mach::{Mach, MachO};
use std::path::Path;

/// The only library a slice may load.
pub const LIBSYSTEM: &str = "/usr/lib/libSystem.B.dylib";

/// C math functions whose results are not correctly rounded (they differ in the last bit
/// between Apple's libm, glibc and msvcrt); an import of any of them (with its `f`/`l` variant)
/// would break the bit-identical results of the other platforms. `sqrt` is among them although
/// Rust's `f64::sqrt` is an instruction: a call would mean something routed it through libm.
const INEXACT_MATH: &[&str] = &[
    "sin",
    "cos",
    "tan",
    "sincos",
    "__sincos_stret",
    "__sincospi_stret",
    "sqrt",
    "cbrt",
    "pow",
    "exp",
    "exp2",
    "expm1",
    "log",
    "log2",
    "log10",
    "log1p",
    "hypot",
    "atan",
    "atan2",
    "asin",
    "acos",
    "sinh",
    "cosh",
    "tanh",
];

/// The C math functions a slice may import, and why: the same calls the linux64 binary makes to
/// glibc, so they are no new source of difference between the platforms.
pub const MATH_FALLBACKS: &[(&str, &str)] = &[(
    "__sincos_stret",
    "f64::sin_cos, which LLVM turns into Apple's sincos: the fallback of the generated \
     sin_cos_batch for |x| >= 1.6e6 (generated/src/c3p.rs; glibc's sin/cos on linux64), and in \
     C3Pslip the body velocity R(phi)^T p_dot (fmu/src/model/slip.rs)",
)];

/// One checked slice.
#[derive(Debug)]
pub struct SliceReport {
    pub arch: DarwinArch,
    pub size: usize,
    /// `LC_BUILD_VERSION` minos (or `LC_VERSION_MIN_MACOSX`), as (major, minor).
    pub deployment_target: (u32, u32),
    /// Imported symbols (leading underscore dropped), sorted.
    pub imports: Vec<String>,
    pub signature: Option<codesign::CodeSignature>,
}

/// Checks a darwin dylib: `arches` are the slices it must hold (a universal file holds them in
/// a fat header, a thin one is one of them); `fmi_exports` the linux64 binary's exports.
pub fn check_dylib(bytes: &[u8], arches: &[DarwinArch], fmi_exports: &[String]) -> Result<Vec<SliceReport>, String> {
    let slices: Vec<(u32, &[u8])> = match Mach::parse(bytes).map_err(|e| format!("not a Mach-O file: {e}"))? {
        Mach::Fat(fat) => {
            let mut out = Vec::new();
            for arch in fat.iter_arches() {
                let arch = arch.map_err(|e| format!("fat header: {e}"))?;
                let range = arch.offset as usize..(arch.offset as usize + arch.size as usize);
                let slice =
                    bytes.get(range.clone()).ok_or_else(|| format!("fat slice {range:?} runs past the file"))?;
                out.push((arch.cputype, slice));
            }
            out
        }
        Mach::Binary(m) => vec![(m.header.cputype, bytes)],
    };
    let found: Vec<String> = slices.iter().map(|(cpu, _)| arch_name(*cpu)).collect();
    let wanted: Vec<String> = arches.iter().map(|a| a.name().to_string()).collect();
    if found != wanted {
        return Err(format!("holds the slices {found:?}, expected {wanted:?}"));
    }
    slices.iter().zip(arches).map(|((_, slice), &arch)| check_slice(slice, arch, fmi_exports)).collect()
}

fn arch_name(cputype: u32) -> String {
    match cputype {
        goblin::mach::cputype::CPU_TYPE_X86_64 => "x86_64".into(),
        goblin::mach::cputype::CPU_TYPE_ARM64 => "arm64".into(),
        other => format!("cputype {other:#x}"),
    }
}

/// (major, minor) of a Mach-O `xxxx.yy.zz` version.
fn version(v: u32) -> (u32, u32) {
    (v >> 16, (v >> 8) & 0xff)
}

fn check_slice(slice: &[u8], arch: DarwinArch, fmi_exports: &[String]) -> Result<SliceReport, String> {
    let a = arch.name();
    let m = MachO::parse(slice, 0).map_err(|e| format!("{a} slice: {e}"))?;

    let mut exports: Vec<String> = m
        .exports()
        .map_err(|e| format!("{a} slice: export trie: {e}"))?
        .into_iter()
        .map(|e| e.name.strip_prefix('_').unwrap_or(&e.name).to_string())
        .collect();
    exports.sort();
    let extra: Vec<_> = exports.iter().filter(|e| !fmi_exports.contains(e)).collect();
    let missing: Vec<_> = fmi_exports.iter().filter(|w| !exports.contains(w)).collect();
    if !extra.is_empty() || !missing.is_empty() {
        return Err(format!(
            "{a} slice must export exactly the FMI functions of the linux64 binary; extra {extra:?}, missing {missing:?}"
        ));
    }

    // goblin lists the library's own install name (LC_ID_DYLIB) among them.
    let deps: Vec<&str> = m.libs.iter().copied().filter(|l| *l != "self" && Some(*l) != m.name).collect();
    if deps != [LIBSYSTEM] {
        return Err(format!("{a} slice loads {deps:?}; only {LIBSYSTEM} is allowed"));
    }

    let mut target = None;
    let mut signature_at = None;
    for lc in &m.load_commands {
        match &lc.command {
            CommandVariant::BuildVersion(b) => target = Some(version(b.minos)),
            CommandVariant::VersionMinMacosx(v) => target = Some(version(v.version)),
            CommandVariant::CodeSignature(s) => signature_at = Some((s.dataoff as usize, s.datasize as usize)),
            _ => {}
        }
    }
    let deployment_target =
        target.ok_or_else(|| format!("{a} slice has no LC_BUILD_VERSION nor LC_VERSION_MIN_MACOSX"))?;
    if deployment_target != arch.deployment_target() {
        return Err(format!(
            "{a} slice has deployment target {deployment_target:?}, expected {:?}",
            arch.deployment_target()
        ));
    }

    let mut imports: Vec<String> = m
        .imports()
        .map_err(|e| format!("{a} slice: bind info: {e}"))?
        .into_iter()
        .map(|i| i.name.strip_prefix('_').unwrap_or(i.name).to_string())
        .collect();
    imports.sort();
    imports.dedup();
    let inexact: Vec<_> = imports
        .iter()
        .filter(|i| {
            let base = i.strip_suffix('f').or_else(|| i.strip_suffix('l')).filter(|b| INEXACT_MATH.contains(b));
            (INEXACT_MATH.contains(&i.as_str()) || base.is_some()) && !MATH_FALLBACKS.iter().any(|(f, _)| f == i)
        })
        .collect();
    if !inexact.is_empty() {
        return Err(format!(
            "{a} slice imports the C math functions {inexact:?}, whose last bit differs between platforms"
        ));
    }

    let signature = match signature_at {
        Some((off, size)) => Some(codesign::verify(slice, off, size).map_err(|e| format!("{a} slice: {e}"))?),
        None if arch == DarwinArch::Arm64 => {
            return Err(format!("{a} slice has no LC_CODE_SIGNATURE (macOS refuses unsigned arm64 code)"))
        }
        None => None,
    };
    Ok(SliceReport { arch, size: slice.len(), deployment_target, imports, signature })
}

/// The darwin files of one model as built: the universal file with both slices, and each thin
/// slice on its own, all against the exports of the model's linux64 binary `linux64`; returns
/// the universal file's reports.
pub fn check_darwin_files(d: &DarwinBinaries, linux64: &Path) -> Result<Vec<SliceReport>, String> {
    let exports = elf_exports(linux64)?;
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()));
    for (arch, path) in &d.slices {
        check_dylib(&read(path)?, &[*arch], &exports).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    check_dylib(&read(&d.universal)?, &DarwinArch::ALL, &exports).map_err(|e| format!("{}: {e}", d.universal.display()))
}

/// One summary line per slice: size, deployment target, signature, imports.
pub fn describe(zip_path: &str, reports: &[SliceReport]) -> Vec<String> {
    reports
        .iter()
        .map(|r| {
            let (major, minor) = r.deployment_target;
            let signed = match &r.signature {
                Some(s) => format!(
                    "ad-hoc signed{} ({} pages of {} B, identifier {})",
                    if s.linker_signed { " by the linker" } else { "" },
                    s.pages,
                    s.page_size,
                    s.identifier
                ),
                None => "unsigned".to_string(),
            };
            format!(
                "{zip_path} [{}] {} bytes, macOS >= {major}.{minor}, {signed}, imports from libSystem: {}",
                r.arch.name(),
                r.size,
                r.imports.join(" ")
            )
        })
        .collect()
}

/// The summary lines of `cargo xtask fmu` for one model's darwin files (checked again here).
pub fn describe_darwin(d: &DarwinBinaries, linux64: &Path) -> Result<Vec<String>, String> {
    let reports = check_darwin_files(d, linux64)?;
    let size = std::fs::metadata(&d.universal).map(|m| m.len()).unwrap_or(0);
    let mut lines = vec![format!("{:<32} {size} bytes ({} KiB), universal (fat-macho)", d.zip_path(), size / 1024)];
    lines.extend(describe(&d.zip_path(), &reports));
    for ((arch, _), seconds) in d.slices.iter().zip(&d.seconds) {
        lines.push(format!("{:<32} {seconds:.1} s, Debian rustc-web + -Zbuild-std, ld64.lld", d.zip_path3(*arch)));
    }
    Ok(lines)
}
