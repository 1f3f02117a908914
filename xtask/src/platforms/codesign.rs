//! The ad-hoc code signature of a Mach-O slice, checked the way the macOS kernel checks it when
//! it maps a page: the `LC_CODE_SIGNATURE` blob is a SuperBlob whose CodeDirectory holds one
//! hash per page of the file up to `codeLimit` (where the signature starts), and one per
//! special slot (info plist, requirements, ...) for the blobs beside it. An arm64 dylib without
//! a valid signature is refused by dyld ("code signature invalid"), and one whose hashes do not
//! match its pages is killed at the first fault on a bad page, so a signature that is there but
//! wrong is as bad as none.
//!
//! Written here because no crate of the registries checks this short of `apple-codesign` (a
//! whole signing tool with its own crypto stack): the format is Apple's `cs_blobs.h`, all
//! fields big-endian. The signature itself is the linker's: LLVM's `ld64.lld` signs every arm64
//! output ad hoc (SHA-256, 4 KiB pages, flags `adhoc|linker-signed`), as Apple's ld does (zig's
//! linker does too, but is not used: see [`super::darwin`]).

use sha2::{Digest, Sha256};

const CSMAGIC_EMBEDDED_SIGNATURE: u32 = 0xfade_0cc0;
const CSMAGIC_CODEDIRECTORY: u32 = 0xfade_0c02;
const CSSLOT_CODEDIRECTORY: u32 = 0;
const CS_HASHTYPE_SHA256: u8 = 2;
/// `CS_ADHOC`: signed without a certificate (what macOS requires of arm64 code at the least).
const CS_ADHOC: u32 = 0x2;
/// `CS_LINKER_SIGNED`: the linker wrote the signature (Apple's ld and zig's do).
const CS_LINKER_SIGNED: u32 = 0x2_0000;
/// CodeDirectory version from which `codeLimit64` exists (`CS_SUPPORTSCODELIMIT64`).
const CD_VERSION_CODELIMIT64: u32 = 0x20300;

/// What a verified signature says (it is ad hoc: [`verify`] refuses any other).
#[derive(Debug)]
pub struct CodeSignature {
    pub identifier: String,
    pub pages: usize,
    pub page_size: usize,
    pub linker_signed: bool,
}

fn be32(b: &[u8], at: usize) -> Result<u32, String> {
    b.get(at..at + 4)
        .map(|x| u32::from_be_bytes([x[0], x[1], x[2], x[3]]))
        .ok_or_else(|| format!("code signature truncated at byte {at}"))
}

/// Checks the embedded signature at `dataoff..dataoff+datasize` of `slice` (one thin Mach-O):
/// the CodeDirectory's page hashes against the pages before the signature, its special-slot
/// hashes against the blobs beside it, and that it is ad hoc.
pub fn verify(slice: &[u8], dataoff: usize, datasize: usize) -> Result<CodeSignature, String> {
    let blob = slice
        .get(dataoff..dataoff + datasize)
        .ok_or_else(|| format!("LC_CODE_SIGNATURE {dataoff}+{datasize} runs past the file ({} bytes)", slice.len()))?;
    let magic = be32(blob, 0)?;
    if magic != CSMAGIC_EMBEDDED_SIGNATURE {
        return Err(format!(
            "signature magic {magic:#x}, expected the embedded SuperBlob {CSMAGIC_EMBEDDED_SIGNATURE:#x}"
        ));
    }
    let count = be32(blob, 8)? as usize;
    let mut blobs = Vec::with_capacity(count);
    for i in 0..count {
        let (kind, offset) = (be32(blob, 12 + 8 * i)?, be32(blob, 16 + 8 * i)? as usize);
        let len = be32(blob, offset + 4)? as usize;
        let bytes = blob.get(offset..offset + len).ok_or_else(|| format!("signature blob {kind} runs past the end"))?;
        blobs.push((kind, bytes));
    }
    let cd = blobs
        .iter()
        .find(|(kind, _)| *kind == CSSLOT_CODEDIRECTORY)
        .map(|(_, b)| *b)
        .ok_or("the signature has no CodeDirectory")?;
    if be32(cd, 0)? != CSMAGIC_CODEDIRECTORY {
        return Err(format!("CodeDirectory magic {:#x}, expected {CSMAGIC_CODEDIRECTORY:#x}", be32(cd, 0)?));
    }
    let version = be32(cd, 8)?;
    let flags = be32(cd, 12)?;
    let hash_offset = be32(cd, 16)? as usize;
    let ident_offset = be32(cd, 20)? as usize;
    let special_slots = be32(cd, 24)? as usize;
    let code_slots = be32(cd, 28)? as usize;
    let mut code_limit = be32(cd, 32)? as u64;
    let (hash_size, hash_type, page_log2) = (cd[36] as usize, cd[37], cd[39]);
    if version >= CD_VERSION_CODELIMIT64 && code_limit == 0 {
        code_limit = u64::from(be32(cd, 56)?) << 32 | u64::from(be32(cd, 60)?);
    }
    let code_limit = code_limit as usize;
    if hash_type != CS_HASHTYPE_SHA256 || hash_size != 32 {
        return Err(format!("CodeDirectory hash type {hash_type} of {hash_size} bytes, expected SHA-256 (2, 32)"));
    }
    if code_limit != dataoff {
        return Err(format!("CodeDirectory codeLimit {code_limit} is not the signature's offset {dataoff}"));
    }
    let page_size = 1usize << page_log2;
    if code_slots != code_limit.div_ceil(page_size) {
        return Err(format!(
            "CodeDirectory has {code_slots} page hashes for {code_limit} bytes of {page_size}-byte pages"
        ));
    }
    let hash_at = |slot: usize| cd.get(slot..slot + hash_size).ok_or("CodeDirectory hash slots run past its end");
    for page in 0..code_slots {
        let range = page * page_size..((page + 1) * page_size).min(code_limit);
        let stored = hash_at(hash_offset + page * hash_size)?;
        if Sha256::digest(&slice[range.clone()])[..] != *stored {
            return Err(format!(
                "code signature: the hash of page {page} (bytes {}..{}) does not match the CodeDirectory",
                range.start, range.end
            ));
        }
    }
    // Special slot n (1: info plist, 2: requirements, ...) sits n hashes before the first page's;
    // zero where the blob is absent.
    for n in 1..=special_slots {
        let stored = hash_at(hash_offset.checked_sub(n * hash_size).ok_or("special slots before the CodeDirectory")?)?;
        let expected = match blobs.iter().find(|(kind, _)| *kind as usize == n) {
            Some((_, b)) => Sha256::digest(b).to_vec(),
            None => vec![0; hash_size],
        };
        if stored != expected.as_slice() {
            return Err(format!("code signature: special slot {n} does not hash the blob beside it"));
        }
    }
    if flags & CS_ADHOC == 0 {
        return Err(format!("CodeDirectory flags {flags:#x} lack CS_ADHOC (an ad-hoc signature is expected)"));
    }
    let ident = cd.get(ident_offset..).unwrap_or_default();
    let identifier = String::from_utf8_lossy(ident.split(|&c| c == 0).next().unwrap_or_default()).into_owned();
    Ok(CodeSignature { identifier, pages: code_slots, page_size, linker_signed: flags & CS_LINKER_SIGNED != 0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `data` followed by an ad-hoc signature of it (CodeDirectory version 0x20100, 4 KiB
    /// pages, no special slots), as a linker writes it; returns the file and the signature's
    /// offset and size.
    fn signed(data: &[u8], flags: u32) -> (Vec<u8>, usize, usize) {
        let pages: Vec<_> = data.chunks(4096).map(|p| Sha256::digest(p).to_vec()).collect();
        let ident = b"test.dylib\0";
        let hash_offset = 48 + ident.len();
        let mut cd = Vec::new();
        for v in
            [CSMAGIC_CODEDIRECTORY, 0, 0x20100, flags, hash_offset as u32, 48, 0, pages.len() as u32, data.len() as u32]
        {
            cd.extend(v.to_be_bytes());
        }
        cd.extend([32, CS_HASHTYPE_SHA256, 0, 12]);
        cd.extend([0u8; 8]); // spare2, scatterOffset
        cd.extend(ident);
        pages.iter().for_each(|h| cd.extend(h));
        let cd_len = cd.len() as u32;
        cd[4..8].copy_from_slice(&cd_len.to_be_bytes());
        let mut sig = Vec::new();
        for v in [CSMAGIC_EMBEDDED_SIGNATURE, 20 + cd_len, 1, CSSLOT_CODEDIRECTORY, 20] {
            sig.extend(v.to_be_bytes());
        }
        sig.extend(cd);
        let mut file = data.to_vec();
        file.extend(&sig);
        (file, data.len(), sig.len())
    }

    fn data() -> Vec<u8> {
        (0..10_000u32).map(|i| (i * 7 % 251) as u8).collect()
    }

    #[test]
    fn a_signature_that_hashes_its_pages_is_accepted() {
        let (file, off, size) = signed(&data(), CS_ADHOC | CS_LINKER_SIGNED);
        let s = verify(&file, off, size).unwrap();
        assert_eq!((s.pages, s.page_size, s.identifier.as_str(), s.linker_signed), (3, 4096, "test.dylib", true));
    }

    #[test]
    fn a_changed_byte_fails_the_hash_of_its_page() {
        let (mut file, off, size) = signed(&data(), CS_ADHOC);
        file[4096 + 5] ^= 1;
        let e = verify(&file, off, size).unwrap_err();
        assert!(e.contains("page 1 (bytes 4096..8192) does not match"), "{e}");
    }

    #[test]
    fn a_signature_that_is_not_ad_hoc_or_not_at_the_end_is_refused() {
        let (file, off, size) = signed(&data(), 0);
        assert!(verify(&file, off, size).unwrap_err().contains("CS_ADHOC"));
        let (mut file, off, size) = signed(&data(), CS_ADHOC);
        file.insert(0, 0);
        assert!(verify(&file, off + 1, size).unwrap_err().contains("codeLimit"));
        assert!(verify(&file, off, size).unwrap_err().contains("magic"));
    }
}
