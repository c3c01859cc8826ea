//! The user data's fields from the program's DWARF (`-g`), against the
//! offsets and sizes the same struct has in a native build of the same file
//! (`offsetof`, `sizeof`: an exact reference), with the encodings its
//! declarations imply.

use std::path::{Path, PathBuf};
use std::process::Command;

use kilobee_kilolib::compile::{PROGRAM_FLAGS, Source, build};
use kilobee_kilolib::program::{Encoding, Program};

fn program_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/programs").join(name)
}

/// `(name, offset, size)` of each field as the native build prints them,
/// built with the robot's struct layout flags (packed, short enums).
fn reference() -> Vec<(String, usize, usize)> {
    let dir = std::env::temp_dir().join(format!("kilobee-dwarf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let exe = dir.join("fields");
    let flags: Vec<&str> =
        PROGRAM_FLAGS.iter().copied().filter(|f| *f != "-c" && *f != "-fvisibility=hidden").collect();
    let ok = Command::new("cc")
        .args(&flags)
        .arg("-DREFERENCE")
        .arg(program_file("fields.c"))
        .arg("-o")
        .arg(&exe)
        .status()
        .unwrap();
    assert!(ok.success());
    let out = Command::new(&exe).output().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let w: Vec<&str> = l.split(' ').collect();
            (w[0].to_string(), w[1].parse().unwrap(), w[2].parse().unwrap())
        })
        .collect()
}

#[test]
fn the_user_data_s_fields_flatten_with_the_native_offsets_and_sizes() {
    let lib = build(&Source { files: vec![program_file("fields.c")], defines: vec![] }).unwrap();
    let program = Program::load(&lib.library).unwrap();
    let fields = program.userdata_fields();
    let got: Vec<(String, usize, usize)> = fields.iter().map(|f| (f.name.clone(), f.offset, f.size)).collect();
    // The bitfield `flag` shares its byte: it is not a field of its own.
    assert_eq!(got, reference());
    use Encoding::*;
    let encodings: Vec<Encoding> = fields.iter().map(|f| f.encoding).collect();
    assert_eq!(
        encodings,
        [
            Signed, Unsigned, Float, Signed, Unsigned, Unsigned, Unsigned, Other, Char, Signed, Signed, Pointer,
            Unsigned, Float
        ]
    );
    // The fields end within the user data (the bitfield's byte after `mode`).
    let last = fields.iter().map(|f| f.offset + f.size).max().unwrap();
    assert_eq!(last, fields.last().unwrap().offset + 8);
    // The program's globals read as they are declared.
    assert_eq!(program.encoding("offset"), Some(Signed));
    assert_eq!(program.encoding("label"), Some(Char));
    assert_eq!(program.encoding("mydata"), Some(Pointer));
    assert_eq!(program.encoding("kilobee_userdata"), Some(Other));
    assert_eq!(program.encoding("no_such_variable"), None);
}

#[test]
fn a_program_without_user_data_has_no_fields() {
    let lib = build(&Source { files: vec![program_file("plain.c")], defines: vec![] }).unwrap();
    let program = Program::load(&lib.library).unwrap();
    assert!(program.userdata_fields().is_empty());
    assert_eq!(program.encoding("loops"), Some(Encoding::Unsigned));
}
