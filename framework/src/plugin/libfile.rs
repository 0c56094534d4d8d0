//! Checks that a plugin path names a shared library this process can load, before the
//! dynamic loader sees it.
//!
//! glibc's loader trusts a library's headers: it maps each loadable segment at the file
//! offset and length they give, and a segment that reaches past the end of a truncated
//! file is mapped all the same. Touching that part raises SIGBUS inside `dlopen`, which
//! kills tact without a message (and an interrupted copy or a half-written build is
//! exactly what a plugin path sometimes points to). So the headers are read and checked
//! here first: a regular, non-empty file; the ELF magic number; the class, byte order and
//! machine of this process; a shared object; and program headers, loadable segments and
//! section header table that all lie within the file. On macOS only the Mach-O magic
//! number is checked (dyld validates the rest itself); elsewhere, only the file itself.
//!
//! The check does not make loading safe against a file that changes between it and
//! `dlopen`: loading a plugin means trusting it. It turns honest mistakes into messages.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// Why the file at a plugin path is not a loadable library, or `Ok`.
pub(crate) fn check_library_file(path: &Path) -> Result<(), String> {
    // `metadata` follows symbolic links: `libfoo.so -> libfoo.so.1` is checked at its target.
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot be inspected: {e}"))?;
    if meta.is_dir() {
        return Err("it is a directory, not a shared library file".into());
    }
    if !meta.is_file() {
        // Opening a FIFO would block, and a device is no library.
        return Err("it is not a regular file (a FIFO, socket or device?)".into());
    }
    let len = meta.len();
    if len == 0 {
        return Err("the file is empty (0 bytes)".into());
    }
    let mut file = File::open(path).map_err(|e| format!("cannot be read: {e}"))?;
    let mut head = Vec::with_capacity(64);
    (&mut file)
        .take(64)
        .read_to_end(&mut head)
        .map_err(|e| format!("cannot be read: {e}"))?;
    #[cfg(target_os = "macos")]
    {
        let _ = &mut file;
        check_macho(&head)
    }
    #[cfg(all(unix, not(target_os = "macos")))]
    {
        check_elf(&head, len, &mut file, &Host::this())
    }
    #[cfg(not(unix))]
    {
        let _ = (&head, &mut file);
        Ok(())
    }
}

/// The first bytes of a file, escaped, for "it starts with …" messages.
fn preview(head: &[u8]) -> String {
    let shown = &head[..head.len().min(16)];
    format!("\"{}\"", shown.escape_ascii())
}

/// A Mach-O image (thin 64-bit or universal), or why not.
#[cfg_attr(not(target_os = "macos"), allow(dead_code))]
fn check_macho(head: &[u8]) -> Result<(), String> {
    // MH_MAGIC_64 as stored by a little-endian build, and FAT_MAGIC / FAT_MAGIC_64 (always
    // big-endian): the images dyld opens on the Macs tact builds for.
    const MAGICS: [[u8; 4]; 3] = [
        [0xcf, 0xfa, 0xed, 0xfe],
        [0xca, 0xfe, 0xba, 0xbe],
        [0xca, 0xfe, 0xba, 0xbf],
    ];
    if head.len() < 4 || !MAGICS.iter().any(|m| head.starts_with(m)) {
        return Err(format!(
            "it is not a Mach-O library (no Mach-O magic number; the file starts with {})",
            preview(head)
        ));
    }
    Ok(())
}

/// What an ELF file must match to load into this process.
#[derive(Clone, Copy, Debug)]
#[cfg_attr(any(not(unix), target_os = "macos"), allow(dead_code))]
struct Host {
    /// ELFCLASS64 rather than ELFCLASS32.
    is_64: bool,
    /// ELFDATA2LSB rather than ELFDATA2MSB.
    little_endian: bool,
    /// `e_machine`, when this architecture is in [`MACHINES`].
    machine: Option<u16>,
}

/// `e_machine` values and names of the architectures Rust's tier-1 and tier-2 Linux
/// targets run on (from the System V ABI's registry).
const MACHINES: [(u16, &str, &str); 10] = [
    (3, "x86", "x86"),
    (8, "mips", "MIPS"),
    (20, "powerpc", "PowerPC"),
    (21, "powerpc64", "PowerPC 64"),
    (22, "s390x", "IBM S/390"),
    (40, "arm", "ARM"),
    (62, "x86_64", "x86-64"),
    (183, "aarch64", "AArch64"),
    (243, "riscv64", "RISC-V"),
    (258, "loongarch64", "LoongArch"),
];

#[cfg_attr(any(not(unix), target_os = "macos"), allow(dead_code))]
impl Host {
    /// This process.
    fn this() -> Self {
        Host {
            is_64: cfg!(target_pointer_width = "64"),
            little_endian: cfg!(target_endian = "little"),
            machine: MACHINES
                .iter()
                .find(|(_, arch, _)| *arch == std::env::consts::ARCH)
                .map(|&(m, _, _)| m),
        }
    }
}

fn machine_name(machine: u16) -> String {
    match MACHINES.iter().find(|(m, _, _)| *m == machine) {
        Some((_, _, name)) => format!("{name} (ELF machine {machine})"),
        None => format!("ELF machine {machine}"),
    }
}

/// Reads fields of one ELF file's class and byte order.
struct Fields<'a> {
    bytes: &'a [u8],
    little_endian: bool,
}

impl Fields<'_> {
    fn u16(&self, at: usize) -> u16 {
        let b = [self.bytes[at], self.bytes[at + 1]];
        if self.little_endian {
            u16::from_le_bytes(b)
        } else {
            u16::from_be_bytes(b)
        }
    }

    fn u32(&self, at: usize) -> u32 {
        let b: [u8; 4] = self.bytes[at..at + 4].try_into().expect("4 bytes");
        if self.little_endian {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        }
    }

    fn u64(&self, at: usize) -> u64 {
        let b: [u8; 8] = self.bytes[at..at + 8].try_into().expect("8 bytes");
        if self.little_endian {
            u64::from_le_bytes(b)
        } else {
            u64::from_be_bytes(b)
        }
    }

    /// An address-sized field: 8 bytes in ELF64, 4 in ELF32.
    fn addr(&self, at: usize, is_64: bool) -> u64 {
        if is_64 {
            self.u64(at)
        } else {
            u64::from(self.u32(at))
        }
    }
}

/// "ends at byte N, past the end of the file (M bytes)" for the truncation messages.
fn past_end(what: &str, end: u128, len: u64) -> String {
    format!(
        "the file is truncated: {what} ends at byte {end}, but the file is only {len} bytes \
         long (an interrupted copy or build? rebuild or copy the library again)"
    )
}

/// An ELF shared object loadable into `host`, or why not. `head` holds the file's first
/// (up to) 64 bytes, `len` is its size, `file` reads the program headers.
#[cfg_attr(any(not(unix), target_os = "macos"), allow(dead_code))]
fn check_elf<F: Read + Seek>(
    head: &[u8],
    len: u64,
    file: &mut F,
    host: &Host,
) -> Result<(), String> {
    if !head.starts_with(b"\x7fELF") {
        return Err(format!(
            "it is not an ELF shared library (no ELF magic number \"\\x7fELF\"; the file \
             starts with {})",
            preview(head)
        ));
    }
    let bits = |is_64: bool| if is_64 { "64-bit" } else { "32-bit" };
    let is_64 = match head.get(4) {
        Some(1) => false,
        Some(2) => true,
        Some(&c) => return Err(format!("its ELF class byte is {c}, neither 32- nor 64-bit")),
        None => return Err(past_end("the ELF identification", 16, len)),
    };
    if is_64 != host.is_64 {
        return Err(format!(
            "it is a {} ELF file, but this tact is {}",
            bits(is_64),
            bits(host.is_64)
        ));
    }
    let order = |le: bool| if le { "little-endian" } else { "big-endian" };
    let little_endian = match head.get(5) {
        Some(1) => true,
        Some(2) => false,
        Some(&d) => return Err(format!("its ELF byte-order byte is {d}, neither 1 nor 2")),
        None => return Err(past_end("the ELF identification", 16, len)),
    };
    if little_endian != host.little_endian {
        return Err(format!(
            "it is a {} ELF file, but this machine is {}",
            order(little_endian),
            order(host.little_endian)
        ));
    }
    let header_size: usize = if is_64 { 64 } else { 52 };
    if head.len() < header_size {
        return Err(past_end("the ELF header", header_size as u128, len));
    }
    let h = Fields {
        bytes: head,
        little_endian,
    };
    match h.u16(16) {
        3 => {}
        1 => return Err("it is a relocatable object (.o), not a shared library: build the plugin crate with `crate-type = [\"cdylib\"]`".into()),
        2 => return Err("it is an executable, not a shared library: build the plugin crate with `crate-type = [\"cdylib\"]`".into()),
        4 => return Err("it is a core dump, not a shared library".into()),
        t => return Err(format!("its ELF type is {t}, not a shared object (3)")),
    }
    let machine = h.u16(18);
    if let Some(m) = host.machine.filter(|&m| m != machine) {
        return Err(format!(
            "it is built for {}, but this tact runs on {}: build the plugin for this machine",
            machine_name(machine),
            machine_name(m)
        ));
    }
    // Field offsets of the ELF header and of one program header, per class (System V ABI).
    let (phoff, shoff, phentsize, phnum, shentsize, shnum) = if is_64 {
        (
            h.u64(32),
            h.u64(40),
            h.u16(54),
            h.u16(56),
            h.u16(58),
            h.u16(60),
        )
    } else {
        (
            u64::from(h.u32(28)),
            u64::from(h.u32(32)),
            h.u16(42),
            h.u16(44),
            h.u16(46),
            h.u16(48),
        )
    };
    let (ph_size, p_offset, p_filesz) = if is_64 { (56, 8, 32) } else { (32, 4, 16) };
    if phnum == 0 {
        return Err("it has no program headers, so there is nothing to load".into());
    }
    if usize::from(phentsize) != ph_size {
        return Err(format!(
            "its program headers are {phentsize} bytes each instead of {ph_size}: a damaged file"
        ));
    }
    // u128: offsets and sizes are read from the file, and must not overflow when added.
    let table_end = u128::from(phoff) + u128::from(phnum) * ph_size as u128;
    if table_end > u128::from(len) {
        return Err(past_end("the program header table", table_end, len));
    }
    let mut table = vec![0u8; usize::from(phnum) * ph_size];
    file.seek(SeekFrom::Start(phoff))
        .and_then(|_| file.read_exact(&mut table))
        .map_err(|e| format!("its program headers cannot be read: {e}"))?;
    let t = Fields {
        bytes: &table,
        little_endian,
    };
    const PT_LOAD: u32 = 1;
    for i in 0..usize::from(phnum) {
        let at = i * ph_size;
        if t.u32(at) != PT_LOAD {
            continue;
        }
        let end =
            u128::from(t.addr(at + p_offset, is_64)) + u128::from(t.addr(at + p_filesz, is_64));
        if end > u128::from(len) {
            return Err(past_end(&format!("loadable segment {i}"), end, len));
        }
    }
    // The loader does not map the section headers, but a table cut off means the file
    // is not what the linker wrote.
    if shoff != 0 {
        // With more than 0xff00 sections the count moves into section 0 (`shnum` = 0):
        // that one entry must still be there.
        let entries = u128::from(shnum.max(1));
        let end = u128::from(shoff) + entries * u128::from(shentsize);
        if end > u128::from(len) {
            return Err(past_end("the section header table", end, len));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    const X86_64: Host = Host {
        is_64: true,
        little_endian: true,
        machine: Some(62),
    };

    /// A minimal ELF64 little-endian shared object for x86-64: the header, then
    /// `segments` PT_LOAD program headers of (offset, filesz), padded to `len` bytes.
    fn elf64(segments: &[(u64, u64)], len: usize) -> Vec<u8> {
        let mut f = vec![0u8; len.max(64 + 56 * segments.len())];
        f[..4].copy_from_slice(b"\x7fELF");
        f[4] = 2; // ELFCLASS64
        f[5] = 1; // ELFDATA2LSB
        f[6] = 1; // EV_CURRENT
        f[16..18].copy_from_slice(&3u16.to_le_bytes()); // ET_DYN
        f[18..20].copy_from_slice(&62u16.to_le_bytes()); // EM_X86_64
        f[32..40].copy_from_slice(&64u64.to_le_bytes()); // e_phoff: right after the header
        f[52..54].copy_from_slice(&64u16.to_le_bytes()); // e_ehsize
        f[54..56].copy_from_slice(&56u16.to_le_bytes()); // e_phentsize
        f[56..58].copy_from_slice(&(segments.len() as u16).to_le_bytes());
        for (i, &(offset, filesz)) in segments.iter().enumerate() {
            let at = 64 + 56 * i;
            f[at..at + 4].copy_from_slice(&1u32.to_le_bytes()); // PT_LOAD
            f[at + 8..at + 16].copy_from_slice(&offset.to_le_bytes());
            f[at + 32..at + 40].copy_from_slice(&filesz.to_le_bytes());
        }
        f.truncate(len);
        f
    }

    fn check(file: &[u8], host: &Host) -> Result<(), String> {
        let head = &file[..file.len().min(64)];
        check_elf(head, file.len() as u64, &mut Cursor::new(file), host)
    }

    #[test]
    fn a_whole_shared_object_passes() {
        // Two segments that end exactly at the end of the 4096-byte file.
        assert_eq!(
            check(&elf64(&[(0, 2048), (2048, 2048)], 4096), &X86_64),
            Ok(())
        );
    }

    #[test]
    fn a_segment_past_the_end_is_truncation() {
        // The second segment claims 4096 bytes from offset 2048: 6144 > 4096.
        let e = check(&elf64(&[(0, 2048), (2048, 4096)], 4096), &X86_64).unwrap_err();
        assert!(
            e.starts_with("the file is truncated: loadable segment 1 ends at byte 6144, but the file is only 4096 bytes long"),
            "{e}"
        );
    }

    #[test]
    fn a_section_table_past_the_end_is_truncation() {
        let mut f = elf64(&[(0, 1024)], 4096);
        // 30 sections of 64 bytes from offset 3000 end at 4920 > 4096.
        f[40..48].copy_from_slice(&3000u64.to_le_bytes());
        f[58..60].copy_from_slice(&64u16.to_le_bytes());
        f[60..62].copy_from_slice(&30u16.to_le_bytes());
        let e = check(&f, &X86_64).unwrap_err();
        assert!(e.contains("section header table ends at byte 4920"), "{e}");
    }

    #[test]
    fn a_header_cut_short_is_truncation() {
        let e = check(&elf64(&[(0, 10)], 40), &X86_64).unwrap_err();
        assert!(
            e.contains("the ELF header ends at byte 64, but the file is only 40 bytes"),
            "{e}"
        );
    }

    #[test]
    fn class_byte_order_type_and_machine_must_match() {
        let f = elf64(&[(0, 1024)], 1024);
        let e = check(
            &f,
            &Host {
                is_64: false,
                ..X86_64
            },
        )
        .unwrap_err();
        assert_eq!(e, "it is a 64-bit ELF file, but this tact is 32-bit");
        let e = check(
            &f,
            &Host {
                little_endian: false,
                ..X86_64
            },
        )
        .unwrap_err();
        assert_eq!(
            e,
            "it is a little-endian ELF file, but this machine is big-endian"
        );
        let e = check(
            &f,
            &Host {
                machine: Some(183),
                ..X86_64
            },
        )
        .unwrap_err();
        assert_eq!(
            e,
            "it is built for x86-64 (ELF machine 62), but this tact runs on AArch64 (ELF machine 183): build the plugin for this machine"
        );
        // An architecture missing from the table skips the machine check only.
        assert_eq!(
            check(
                &f,
                &Host {
                    machine: None,
                    ..X86_64
                }
            ),
            Ok(())
        );
        let mut exe = f.clone();
        exe[16] = 2; // ET_EXEC
        assert!(check(&exe, &X86_64)
            .unwrap_err()
            .starts_with("it is an executable"));
    }

    #[test]
    fn text_is_not_elf_and_says_how_it_starts() {
        let e = check(b"#!/bin/sh\necho hello\n", &X86_64).unwrap_err();
        assert_eq!(
            e,
            "it is not an ELF shared library (no ELF magic number \"\\x7fELF\"; the file starts with \"#!/bin/sh\\necho h\")"
        );
    }

    #[test]
    fn mach_o_magic_numbers() {
        // MH_MAGIC_64 little-endian, then FAT_MAGIC.
        assert_eq!(check_macho(&[0xcf, 0xfa, 0xed, 0xfe, 7, 0, 0, 1]), Ok(()));
        assert_eq!(check_macho(&[0xca, 0xfe, 0xba, 0xbe, 0, 0, 0, 2]), Ok(()));
        let e = check_macho(b"\x7fELF\x02\x01\x01").unwrap_err();
        assert!(e.starts_with("it is not a Mach-O library"), "{e}");
    }
}
