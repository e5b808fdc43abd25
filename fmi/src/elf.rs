//! Checks that a file is an x86-64 Linux shared library that exports the FMI
//! 2.0 functions, before `platoon fmu` packs it as an FMU's binary.
//!
//! Reads the ELF64 header, the section headers and the dynamic symbol table
//! (`.dynsym` and its string table); nothing is loaded or run.

use std::path::Path;

/// The functions whose absence makes a binary useless as an FMU.
pub const REQUIRED: [&str; 6] = [
    "fmi2Instantiate",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2DoStep",
    "fmi2GetReal",
    "fmi2FreeInstance",
];

#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ElfError {
    #[error("cannot read {path}: {reason}")]
    Read { path: String, reason: String },
    #[error("{path} is not an ELF file (it starts with {start:?})")]
    NotElf { path: String, start: String },
    #[error("{path} is not a 64-bit little-endian x86-64 ELF file")]
    WrongArch { path: String },
    #[error("{path} is an ELF file but not a shared library (e_type {e_type})")]
    NotShared { path: String, e_type: u16 },
    #[error("{path} is truncated or malformed ({what})")]
    Malformed { path: String, what: &'static str },
    #[error("{path} does not export {missing} (not an FMI 2.0 binary)")]
    MissingSymbols { path: String, missing: String },
}

fn u16_at(b: &[u8], off: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(off..off + 2)?.try_into().ok()?))
}
fn u32_at(b: &[u8], off: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(off..off + 4)?.try_into().ok()?))
}
fn u64_at(b: &[u8], off: usize) -> Option<usize> {
    let v = u64::from_le_bytes(b.get(off..off + 8)?.try_into().ok()?);
    usize::try_from(v).ok()
}

/// The names of the defined symbols of the dynamic symbol table.
fn dynamic_symbols(b: &[u8]) -> Option<Vec<String>> {
    let shoff = u64_at(b, 0x28)?;
    let shentsize = u16_at(b, 0x3A)? as usize;
    let shnum = u16_at(b, 0x3C)? as usize;
    if shentsize < 64 {
        return None;
    }
    let section = |i: usize| -> Option<(u32, usize, usize, usize)> {
        let h = shoff.checked_add(i.checked_mul(shentsize)?)?;
        // sh_type, sh_offset, sh_size, sh_link
        Some((
            u32_at(b, h + 4)?,
            u64_at(b, h + 24)?,
            u64_at(b, h + 32)?,
            u32_at(b, h + 40)? as usize,
        ))
    };
    const SHT_DYNSYM: u32 = 11;
    let (_, off, size, link) = (0..shnum).filter_map(section).find(|s| s.0 == SHT_DYNSYM)?;
    let (_, str_off, str_size, _) = section(link)?;
    let strtab = b.get(str_off..str_off.checked_add(str_size)?)?;
    let syms = b.get(off..off.checked_add(size)?)?;
    let mut names = vec![];
    for sym in syms.chunks_exact(24) {
        let name = u32_at(sym, 0)? as usize;
        let defined = u16_at(sym, 6)? != 0;
        let rest = strtab.get(name..)?;
        let end = rest.iter().position(|&c| c == 0)?;
        if defined {
            names.push(String::from_utf8_lossy(&rest[..end]).into_owned());
        }
    }
    Some(names)
}

/// Checks `bytes` (read from `path`) as an FMU binary for linux64.
pub fn check_fmu_binary_bytes(path: &str, b: &[u8]) -> Result<(), ElfError> {
    if b.len() < 64 || &b[..4] != b"\x7fELF" {
        let start = String::from_utf8_lossy(&b[..b.len().min(16)]).into_owned();
        return Err(ElfError::NotElf {
            path: path.into(),
            start,
        });
    }
    if b[4] != 2 || b[5] != 1 || u16_at(b, 18) != Some(62) {
        return Err(ElfError::WrongArch { path: path.into() });
    }
    let e_type = u16_at(b, 16).unwrap_or(0);
    if e_type != 3 {
        return Err(ElfError::NotShared {
            path: path.into(),
            e_type,
        });
    }
    let names = dynamic_symbols(b).ok_or_else(|| ElfError::Malformed {
        path: path.into(),
        what: "no readable dynamic symbol table",
    })?;
    let missing: Vec<&str> = REQUIRED
        .iter()
        .copied()
        .filter(|r| !names.iter().any(|n| n == r))
        .collect();
    if !missing.is_empty() {
        return Err(ElfError::MissingSymbols {
            path: path.into(),
            missing: missing.join(", "),
        });
    }
    Ok(())
}

/// Reads and checks the file at `path`.
pub fn check_fmu_binary(path: &Path) -> Result<(), ElfError> {
    let shown = path.display().to_string();
    let b = std::fs::read(path).map_err(|e| ElfError::Read {
        path: shown.clone(),
        reason: e.to_string(),
    })?;
    check_fmu_binary_bytes(&shown, &b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_and_truncated_files_are_refused() {
        let e = check_fmu_binary_bytes("props.toml", b"[a]\nb = 1\n").unwrap_err();
        assert!(matches!(e, ElfError::NotElf { .. }), "{e}");
        let mut elf = vec![0u8; 64];
        elf[..4].copy_from_slice(b"\x7fELF");
        elf[4] = 2;
        elf[5] = 1;
        elf[18] = 62;
        elf[16] = 2; // an executable
        let e = check_fmu_binary_bytes("a.out", &elf).unwrap_err();
        assert_eq!(
            e,
            ElfError::NotShared {
                path: "a.out".into(),
                e_type: 2
            }
        );
        elf[16] = 3;
        let e = check_fmu_binary_bytes("x.so", &elf).unwrap_err();
        assert!(matches!(e, ElfError::Malformed { .. }), "{e}");
        elf[18] = 183;
        let e = check_fmu_binary_bytes("arm.so", &elf).unwrap_err();
        assert!(matches!(e, ElfError::WrongArch { .. }), "{e}");
    }

    #[test]
    fn a_shared_library_without_fmi_symbols_is_refused() {
        // Some system library that surely is a shared object: libc.
        let libc = [
            "/lib/x86_64-linux-gnu/libc.so.6",
            "/usr/lib/x86_64-linux-gnu/libc.so.6",
        ]
        .into_iter()
        .map(Path::new)
        .find(|p| p.is_file());
        let Some(libc) = libc else { return };
        let e = check_fmu_binary(libc).unwrap_err();
        match e {
            ElfError::MissingSymbols { missing, .. } => assert!(missing.contains("fmi2DoStep")),
            e => panic!("{e}"),
        }
    }
}
