//! What a built binary is made of, read with binutils: the glibc symbol versions it needs
//! (`readelf`), its exports (ELF dynamic symbols, PE export table) and the DLLs it imports
//! (`x86_64-w64-mingw32-objdump`); the package contract every binary is held to.

use super::{Binary, Platform, ZIG_REQUIREMENTS};
use std::path::Path;
use std::process::{Command, Stdio};

/// Highest glibc symbol version a shipped linux binary may need (manylinux2014).
pub const MAX_GLIBC: (u32, u32) = (2, 17);

/// Windows DLLs the shipped C3P.dll may import: all part of every Windows 10.
pub const DLL_IMPORT_ALLOW: &[&str] = &[
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "userenv.dll",
    "ws2_32.dll",
    "advapi32.dll",
    "bcrypt.dll",
    "bcryptprimitives.dll",
    "api-ms-win-core-synch-l1-2-0.dll",
];

pub(super) fn capture(cmd: &mut Command) -> Result<String, String> {
    let shown = format!("{cmd:?}");
    let out = cmd.stderr(Stdio::inherit()).output().map_err(|e| format!("cannot run {shown}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{shown} failed ({})", out.status));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Highest `GLIBC_x.y` among the symbol versions a linux binary needs (readelf works on any ELF).
pub fn max_glibc(so: &Path) -> Result<Option<(u32, u32)>, String> {
    let text = capture(Command::new("readelf").args(["-W", "--dyn-syms", "-V"]).arg(so))?;
    let mut best = None;
    for piece in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.')) {
        if let Some(v) = piece.strip_prefix("GLIBC_") {
            let mut it = v.split('.').map(|x| x.parse::<u32>());
            if let (Some(Ok(a)), Some(Ok(b))) = (it.next(), it.next()) {
                best = best.max(Some((a, b)));
            }
        }
    }
    Ok(best)
}

/// Defined dynamic symbols of an ELF library (`readelf --dyn-syms`, Ndx not UND).
pub fn elf_exports(so: &Path) -> Result<Vec<String>, String> {
    let text = capture(Command::new("readelf").args(["-W", "--dyn-syms"]).arg(so))?;
    let mut names = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        // Num: Value Size Type Bind Vis Ndx Name
        if f.len() >= 8 && f[0].ends_with(':') && f[6] != "UND" && f[6] != "Ndx" && f[4] != "LOCAL" {
            names.push(f[7].split('@').next().unwrap_or(f[7]).to_string());
        }
    }
    Ok(names)
}

/// DLL names imported by a PE file and its exported names (`x86_64-w64-mingw32-objdump -p`).
pub fn pe_imports_exports(dll: &Path) -> Result<(Vec<String>, Vec<String>), String> {
    let text = capture(Command::new("x86_64-w64-mingw32-objdump").arg("-p").arg(dll))?;
    let imports =
        text.lines().filter_map(|l| l.trim().strip_prefix("DLL Name: ")).map(|s| s.trim().to_string()).collect();
    let mut exports = Vec::new();
    let mut in_names = false;
    for l in text.lines() {
        if l.contains("[Ordinal/Name Pointer] Table") {
            in_names = true;
            continue;
        }
        if in_names {
            match l.trim().split_once(']') {
                Some((_, name)) if l.trim().starts_with('[') => exports.push(name.trim().to_string()),
                _ => in_names = false,
            }
        }
    }
    Ok((imports, exports))
}

/// The package contract of each binary: it exports exactly the functions of the FMI function
/// table (`c3p_fmu::fmi::func`: the 44 of FMI 2.0 and the 75 of FMI 3.0) and nothing else; linux
/// binaries within the glibc baseline when zig-linked (reported either way).
pub(super) fn check_binary_file(b: &Binary) -> Result<(), String> {
    let exports = if b.platform == Platform::Win64 { pe_imports_exports(&b.path)?.1 } else { elf_exports(&b.path)? };
    let wanted = crate::load::exported_functions();
    let extra: Vec<_> = exports.iter().filter(|e| !wanted.contains(&e.as_str())).collect();
    let missing: Vec<_> = wanted.iter().filter(|w| !exports.iter().any(|e| e == *w)).collect();
    if !extra.is_empty() || !missing.is_empty() {
        return Err(format!(
            "{}: must export exactly the fmi2 and fmi3 functions of the table; extra {extra:?}, missing {missing:?}",
            b.path.display()
        ));
    }
    if b.platform != Platform::Win64 && b.route.contains("zig") {
        let v = max_glibc(&b.path)?;
        if v > Some(MAX_GLIBC) {
            return Err(format!("{} needs glibc {v:?}, more than {MAX_GLIBC:?}", b.path.display()));
        }
    }
    Ok(())
}

/// The binaries as shipped: linux ones within the glibc baseline, the DLL's imports within
/// Windows 10 (printed either way).
pub(super) fn check_shipped(binaries: &[Binary]) -> Result<(), String> {
    for b in binaries {
        match b.platform {
            Platform::Win64 => {
                let (imports, _) = pe_imports_exports(&b.path)?;
                println!("    {} imports: {}", b.zip_path(), imports.join(", "));
                for i in &imports {
                    if !DLL_IMPORT_ALLOW.contains(&i.to_ascii_lowercase().as_str()) {
                        return Err(format!("C3P.dll imports {i}, which is not on the Windows 10 allow-list"));
                    }
                }
            }
            _ => {
                let v = max_glibc(&b.path)?.unwrap_or((0, 0));
                println!("    {} needs at most GLIBC_{}.{}", b.zip_path(), v.0, v.1);
                if v > MAX_GLIBC {
                    return Err(format!(
                        "{} needs GLIBC_{}.{} > 2.17 (is cargo-zigbuild set up? {ZIG_REQUIREMENTS})",
                        b.zip_path(),
                        v.0,
                        v.1
                    ));
                }
            }
        }
    }
    Ok(())
}
