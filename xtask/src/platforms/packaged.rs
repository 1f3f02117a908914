//! The binaries as packaged: read back out of `C3P.fmu` (FMI 2.0 platform directories) and
//! `C3P3.fmu` (FMI 3.0 platform tuples), or the slip model's two, each byte-identical to the
//! built binary and no other binary in either archive; the platform stage runs these copies.
//! fmpy validates the FMI 3.0 one.

use super::darwin::{DarwinArch, DarwinBinaries};
use super::Binary;
use crate::model::Model;
use std::io::Read;
use std::path::{Path, PathBuf};

/// One built binary as found in the two FMUs (unpacked under `target/platforms/unpacked`).
pub(super) struct Packaged {
    pub fmi2: PathBuf,
    pub fmi3: PathBuf,
}

/// The darwin dylibs as found in the two FMUs: the universal one of FMI 2.0, the slices of
/// FMI 3.0 (in the order of [`DarwinArch::ALL`]).
pub(super) struct PackagedDarwin {
    pub universal: PathBuf,
    pub slices: Vec<(DarwinArch, PathBuf)>,
}

/// Unpacks the binaries of `model`'s FMUs in `target/fmu` (`C3P.fmu` and `C3P3.fmu`), in the
/// order of `binaries`, and the darwin dylibs when built.
pub(super) fn unpack(
    root: &Path,
    model: Model,
    binaries: &[Binary],
    darwin: Option<&DarwinBinaries>,
) -> Result<(Vec<Packaged>, Option<PackagedDarwin>), String> {
    let [name2, name3] = model.fmu_names();
    let mut items2: Vec<(String, PathBuf)> =
        binaries.iter().map(|b| (b.platform.zip_path(model), b.path.clone())).collect();
    let mut items3: Vec<(String, PathBuf)> =
        binaries.iter().map(|b| (b.platform.zip_path3(model), b.path.clone())).collect();
    if let Some(d) = darwin {
        let (d2, d3) = d.entries();
        items2.extend(d2);
        items3.extend(d3);
    }
    let mut fmi2 = unpack_one(root, &name2, &items2)?;
    let mut fmi3 = unpack_one(root, &name3, &items3)?;
    let darwin = darwin.map(|d| {
        let slices: Vec<_> = d.slices.iter().map(|(a, _)| *a).zip(fmi3.split_off(binaries.len())).collect();
        PackagedDarwin { universal: fmi2.remove(binaries.len()), slices }
    });
    let packaged = fmi2.into_iter().zip(fmi3).map(|(fmi2, fmi3)| Packaged { fmi2, fmi3 }).collect();
    Ok((packaged, darwin))
}

/// Unpacks `items` (path in the archive, the built file it must equal) from `target/fmu/<name>`,
/// which must hold no other binary; returns the unpacked paths in the order of `items`.
fn unpack_one(root: &Path, name: &str, items: &[(String, PathBuf)]) -> Result<Vec<PathBuf>, String> {
    let fmu = root.join("target/fmu").join(name);
    let file = std::fs::File::open(&fmu).map_err(|e| format!("cannot open {}: {e}", fmu.display()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let names: Vec<String> =
        zip.file_names().map(|n| n.map(|n| n.into_owned())).collect::<Result<_, _>>().map_err(|e| e.to_string())?;
    let mut found: Vec<String> =
        names.into_iter().filter(|n| n.starts_with("binaries/") && !n.ends_with('/')).collect();
    let mut wanted: Vec<String> = items.iter().map(|(entry, _)| entry.clone()).collect();
    found.sort();
    wanted.sort();
    if found != wanted {
        return Err(format!("{name} holds the binaries {found:?}, expected {wanted:?}"));
    }
    let dir = root.join("target/platforms/unpacked").join(name.trim_end_matches(".fmu"));
    let mut out = Vec::new();
    for (entry, built_path) in items {
        let mut bytes = Vec::new();
        zip.by_name(entry)
            .and_then(|mut f| Ok(f.read_to_end(&mut bytes)?))
            .map_err(|e| format!("{name}: {entry}: {e}"))?;
        let built = std::fs::read(built_path).map_err(|e| format!("cannot read {}: {e}", built_path.display()))?;
        if bytes != built {
            return Err(format!("{name}: {entry} is not the built {}", built_path.display()));
        }
        let path = dir.join(entry);
        std::fs::create_dir_all(path.parent().expect("binaries/<platform>/")).map_err(|e| e.to_string())?;
        std::fs::write(&path, &bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        out.push(path);
    }
    println!("    {name}: {}, each byte-identical to the built binary", wanted.join(", "));
    Ok(out)
}

/// fmpy's `validate_fmu` on `model`'s FMI 3.0 FMU; without a python with fmpy an error in CI,
/// else a note.
pub(super) fn validate3(root: &Path, model: Model) -> Result<(), String> {
    let [_, name3] = model.fmu_names();
    let fmu3 = root.join("target/fmu").join(&name3);
    let verdict = crate::validate(root, &fmu3)?;
    if verdict.starts_with("skipped") && std::env::var_os("CI").is_some() {
        return Err(format!("{name3} not validated: {verdict}"));
    }
    println!("    {name3}: {verdict}");
    Ok(())
}
