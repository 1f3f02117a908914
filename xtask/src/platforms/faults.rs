//! Broken copies of a good universal dylib, each of which the Mach-O checks ([`super::macho`])
//! must refuse with the reason it was broken for: a missing arm64 slice, a changed byte in a
//! signed page, the signature's load command removed, an export renamed, another deployment
//! target. A check that passed one of them would pass a binary macOS refuses (or one that is
//! not the FMU's), so the platform stage fails then.

use super::darwin::DarwinArch;
use super::macho::check_dylib;
use goblin::mach::load_command::CommandVariant;
use goblin::mach::{Mach, MachO};

const LC_CODE_SIGNATURE: u32 = 0x1d;
/// Size of `mach_header_64`: the load commands follow it.
const MACH_HEADER_64: usize = 32;

/// One broken copy: what was done, the bytes, and what the refusal must say.
struct Fault {
    what: &'static str,
    bytes: Vec<u8>,
    reason: &'static str,
}

/// Byte ranges of the slices of a fat file, in its order.
fn slice_ranges(fat: &[u8]) -> Result<Vec<(u32, std::ops::Range<usize>)>, String> {
    let Mach::Fat(multi) = Mach::parse(fat).map_err(|e| e.to_string())? else {
        return Err("the universal dylib is not a fat file".into());
    };
    let mut out = Vec::new();
    for arch in multi.iter_arches() {
        let a = arch.map_err(|e| e.to_string())?;
        out.push((a.cputype, a.offset as usize..(a.offset + a.size) as usize));
    }
    Ok(out)
}

fn le32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Removes the first load command `cmd` from a thin 64-bit slice (the later ones move up).
fn remove_load_command(slice: &mut [u8], cmd: u32) -> Result<(), String> {
    let (ncmds, sizeofcmds) = (le32(slice, 16), le32(slice, 20) as usize);
    let end = MACH_HEADER_64 + sizeofcmds;
    let mut at = MACH_HEADER_64;
    for _ in 0..ncmds {
        let size = le32(slice, at + 4) as usize;
        if le32(slice, at) == cmd {
            slice.copy_within(at + size..end, at);
            slice[end - size..end].fill(0);
            slice[16..20].copy_from_slice(&(ncmds - 1).to_le_bytes());
            slice[20..24].copy_from_slice(&((sizeofcmds - size) as u32).to_le_bytes());
            return Ok(());
        }
        at += size;
    }
    Err(format!("no load command {cmd:#x} to remove"))
}

/// Where the export trie of a thin slice lies.
fn export_trie(slice: &[u8]) -> Result<std::ops::Range<usize>, String> {
    let m = MachO::parse(slice, 0).map_err(|e| e.to_string())?;
    for lc in &m.load_commands {
        match &lc.command {
            CommandVariant::DyldInfoOnly(d) | CommandVariant::DyldInfo(d) if d.export_size > 0 => {
                return Ok(d.export_off as usize..(d.export_off + d.export_size) as usize)
            }
            CommandVariant::DyldExportsTrie(t) => return Ok(t.dataoff as usize..(t.dataoff + t.datasize) as usize),
            _ => {}
        }
    }
    Err("no export trie".into())
}

/// The file offset of a slice's deployment target field (LC_BUILD_VERSION minos or
/// LC_VERSION_MIN_MACOSX version).
fn deployment_target_field(slice: &[u8]) -> Result<usize, String> {
    let m = MachO::parse(slice, 0).map_err(|e| e.to_string())?;
    m.load_commands
        .iter()
        .find_map(|lc| match lc.command {
            CommandVariant::BuildVersion(_) => Some(lc.offset + 12),
            CommandVariant::VersionMinMacosx(_) => Some(lc.offset + 8),
            _ => None,
        })
        .ok_or_else(|| "no deployment target".into())
}

fn faults(good: &[u8]) -> Result<Vec<Fault>, String> {
    let ranges = slice_ranges(good)?;
    let range_of = |cpu: u32| {
        ranges.iter().find(|(c, _)| *c == cpu).map(|(_, r)| r.clone()).ok_or(format!("no slice of cputype {cpu:#x}"))
    };
    let x86 = range_of(goblin::mach::cputype::CPU_TYPE_X86_64)?;
    let arm = range_of(goblin::mach::cputype::CPU_TYPE_ARM64)?;
    let mut out = Vec::new();

    let mut only_x86 = fat_macho::FatWriter::new();
    only_x86.add(good[x86.clone()].to_vec()).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    only_x86.write_to(&mut bytes).map_err(|e| e.to_string())?;
    out.push(Fault { what: "the arm64 slice left out", bytes, reason: "holds the slices" });

    let mut bytes = good.to_vec();
    let in_second_page = arm.start + 4096 + 123;
    bytes[in_second_page] ^= 0x01;
    out.push(Fault { what: "one bit of the arm64 slice's second page flipped", bytes, reason: "does not match" });

    let mut bytes = good.to_vec();
    remove_load_command(&mut bytes[arm.clone()], LC_CODE_SIGNATURE)?;
    out.push(Fault { what: "LC_CODE_SIGNATURE removed from the arm64 slice", bytes, reason: "no LC_CODE_SIGNATURE" });

    let mut bytes = good.to_vec();
    let trie = export_trie(&good[x86.clone()])?;
    let label = b"Terminate\0";
    let trie_bytes = &good[x86.start + trie.start..x86.start + trie.end];
    let at =
        trie_bytes.windows(label.len()).position(|w| w == label).ok_or("no `Terminate` edge in the export trie")?;
    bytes[x86.start + trie.start + at] = b'X';
    out.push(Fault { what: "fmi*Terminate renamed in the x86_64 slice's export trie", bytes, reason: "missing" });

    let mut bytes = good.to_vec();
    let field = x86.start + deployment_target_field(&good[x86.clone()])?;
    bytes[field + 2] += 1; // one major version later
    out.push(Fault { what: "the x86_64 slice's deployment target raised", bytes, reason: "deployment target" });
    Ok(out)
}

/// Checks that every broken copy of `good` (a universal dylib that passes) is refused for its
/// reason; returns one line per copy.
pub fn check_broken_copies(good: &[u8], fmi_exports: &[String]) -> Result<Vec<String>, String> {
    check_dylib(good, &DarwinArch::ALL, fmi_exports).map_err(|e| format!("the good copy is refused: {e}"))?;
    let mut lines = Vec::new();
    for f in faults(good)? {
        match check_dylib(&f.bytes, &DarwinArch::ALL, fmi_exports) {
            Ok(_) => return Err(format!("a copy with {} passes the Mach-O checks", f.what)),
            Err(e) if !e.contains(f.reason) => {
                return Err(format!("a copy with {} is refused, but not for it: {e}", f.what))
            }
            Err(e) => {
                let short: String = e.chars().take(110).collect();
                lines.push(format!("{}: refused ({short}{})", f.what, if e.len() > 110 { "…" } else { "" }));
            }
        }
    }
    Ok(lines)
}
