//! A variant of the workspace with another generated model, without touching
//! `generated/src/c3p.rs`: a directory holding copies of the `generated`, `model` and `fmu` crates (the
//! emitted source in place of `generated/src/c3p.rs`, the crates' sources and manifests as they
//! are, minus their dev-dependencies: the repository's test helpers), a workspace manifest with
//! just these two members and the profiles of the real one, and its lock file (the same crate
//! versions, nothing fetched anew). Used by the N-caster stage of `cargo xtask test`
//! (`casters.rs`) and by `tests/add_parameter.rs` (included there with `#[path]`).

use std::path::Path;

/// Writes `bytes` to `path` unless it holds them already: an unchanged file keeps its mtime, so
/// cargo rebuilds only what changed (the next run of a variant is a warm build).
fn put(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if std::fs::read(path).ok().as_deref() == Some(bytes) {
        return Ok(());
    }
    std::fs::write(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Copies the tree `from` to `to`, except the files at `skip`.
fn copy_dir(from: &Path, to: &Path, skip: &Path) -> Result<(), String> {
    std::fs::create_dir_all(to).map_err(|e| format!("cannot create {}: {e}", to.display()))?;
    let entries = std::fs::read_dir(from).map_err(|e| format!("cannot read {}: {e}", from.display()))?;
    for e in entries {
        let e = e.map_err(|e| format!("cannot read {}: {e}", from.display()))?;
        let target = to.join(e.file_name());
        if e.path().is_dir() {
            copy_dir(&e.path(), &target, skip)?;
        } else if e.path() != skip {
            let bytes = std::fs::read(e.path()).map_err(|err| format!("cannot read {}: {err}", e.path().display()))?;
            put(&target, &bytes)?;
        }
    }
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    put(path, text.as_bytes())
}

fn read(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// Writes the variant into `dir`: the crates `generated` (with `c3p_rs` as its `src/c3p.rs`),
/// `model` and `fmu` (their `src/` and `examples/`) of the workspace at `root`. Files already there with
/// the same content are left alone (see [`put`]); files that are not in the workspace any more
/// are left too (no module names them).
pub fn create(root: &Path, dir: &Path, c3p_rs: &str) -> Result<(), String> {
    for (krate, parts) in
        [("generated", &["src"][..]), ("model", &["src", "examples"][..]), ("fmu", &["src", "examples"][..])]
    {
        for part in parts {
            let skip = root.join("generated/src/c3p.rs");
            copy_dir(&root.join(krate).join(part), &dir.join(krate).join(part), &skip)?;
        }
        let manifest = read(&root.join(krate).join("Cargo.toml"))?;
        let manifest = manifest.split("[dev-dependencies]").next().unwrap_or_default();
        write(&dir.join(krate).join("Cargo.toml"), manifest)?;
    }
    write(&dir.join("generated/src/c3p.rs"), c3p_rs)?;
    let workspace = read(&root.join("Cargo.toml"))?;
    let members = workspace
        .lines()
        .find(|l| l.starts_with("members = ["))
        .ok_or_else(|| format!("{}: no `members = [` line", root.join("Cargo.toml").display()))?;
    write(&dir.join("Cargo.toml"), &workspace.replace(members, r#"members = ["generated", "model", "fmu"]"#))?;
    write(&dir.join("Cargo.lock"), &read(&root.join("Cargo.lock"))?)?;
    Ok(())
}

/// Adds the workspace crate `krate` (its `src/` and manifest, without dev-dependencies) to the
/// variant at `dir`, as a member: for tests that change a crate's source in the copy.
#[allow(dead_code)] // used by tests/add_parameter.rs, not by the stage
pub fn add_crate(root: &Path, dir: &Path, krate: &str) -> Result<(), String> {
    copy_dir(&root.join(krate).join("src"), &dir.join(krate).join("src"), Path::new(""))?;
    let manifest = read(&root.join(krate).join("Cargo.toml"))?;
    let manifest = manifest.split("[dev-dependencies]").next().unwrap_or_default();
    write(&dir.join(krate).join("Cargo.toml"), manifest)?;
    let ws = read(&dir.join("Cargo.toml"))?;
    let members = ws.lines().find(|l| l.starts_with("members = [")).ok_or("no members line")?.to_string();
    if !members.contains(&format!("\"{krate}\"")) {
        write(&dir.join("Cargo.toml"), &ws.replace(&members, &members.replace("]", &format!(", \"{krate}\"]"))))?;
    }
    Ok(())
}
