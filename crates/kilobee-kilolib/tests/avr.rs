//! Every shipped robot program compiles for the Kilobot's ATmega328P with
//! kilolib's usual flags and fits the chip: code under 28 KB of the 32 KB of
//! flash (the bootloader takes the rest) and static data under 1.5 KB of the 2
//! KB of SRAM (the stack needs the rest). Needs Debian's gcc-avr, avr-libc and
//! binutils-avr, which the README's test command installs when missing.

use std::path::Path;
use std::process::Command;

const FLAGS: [&str; 8] = [
    "-mmcu=atmega328p",
    "-Os",
    "-funsigned-char",
    "-funsigned-bitfields",
    "-fpack-struct",
    "-fshort-enums",
    "-DF_CPU=8000000",
    // Zero-initialised globals count in .bss, where avr-size sees them.
    "-fno-common",
];

#[test]
fn shipped_programs_build_for_the_atmega328p_and_fit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robots = root.join("../../robots");
    let include = root.join("c/include");
    let out = std::env::temp_dir().join(format!("kilobee-avr-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let mut programs: Vec<_> = std::fs::read_dir(&robots)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "c"))
        .collect();
    programs.sort();
    assert!(programs.len() >= 2, "{programs:?}");
    for program in &programs {
        let name = program.file_stem().unwrap().to_string_lossy().into_owned();
        let object = out.join(format!("{name}.o"));
        let o = Command::new("avr-gcc")
            .args(FLAGS)
            .args(["-Wall", "-Werror", "-c"])
            .arg("-I")
            .arg(&include)
            .arg(program)
            .arg("-o")
            .arg(&object)
            .output()
            .expect("avr-gcc runs: install gcc-avr avr-libc binutils-avr (the README's test command does)");
        assert!(o.status.success(), "{name}.c for the ATmega328P:\n{}", String::from_utf8_lossy(&o.stderr));
        let size = Command::new("avr-size").arg(&object).output().expect("avr-size runs (binutils-avr)");
        let text = String::from_utf8_lossy(&size.stdout);
        let fields: Vec<u64> =
            text.lines().nth(1).unwrap().split_whitespace().take(3).map(|x| x.parse().unwrap()).collect();
        let (code, data, bss) = (fields[0], fields[1], fields[2]);
        eprintln!("{name}: text {code} B, data {data} B, bss {bss} B");
        assert!(code + data < 28 * 1024, "{name}: {} B of flash", code + data);
        assert!(data + bss < 1536, "{name}: {} B of static data", data + bss);
    }
    std::fs::remove_dir_all(&out).unwrap();
}
