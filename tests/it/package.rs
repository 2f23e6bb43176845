//! `fmu-meta package DIR OUT`, the one packager of the FMU archives (build-fmu.sh, the bench's
//! Feedthrough FMU): every file below DIR, modelDescription.xml first, contents intact, and
//! the same bytes for the same inputs.

use std::io::Read;
use std::path::Path;
use std::process::Command;

fn package(dir: &Path, out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_fmu-meta"))
        .arg("package")
        .args([dir, out])
        .output()
        .expect("run fmu-meta");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn packages_every_file_in_a_fixed_order_with_the_same_bytes_each_time() {
    let tmp = std::env::temp_dir().join(format!("astsmc-package-test-{}", std::process::id()));
    let stage = tmp.join("M");
    let files: [(&str, Vec<u8>); 4] = [
        ("modelDescription.xml", b"<fmiModelDescription/>".to_vec()),
        (
            "binaries/linux64/M.so",
            (0..=255u8).cycle().take(70_000).collect(),
        ),
        ("documentation/index.html", b"<html></html>".to_vec()),
        ("resources/a/b.txt", b"b".to_vec()),
    ];
    for (name, data) in &files {
        let p = stage.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, data).unwrap();
    }
    let (a, b) = (tmp.join("a.fmu"), tmp.join("b.fmu"));
    package(&stage, &a);
    package(&stage, &b);
    let bytes = std::fs::read(&a).unwrap();
    assert_eq!(bytes, std::fs::read(&b).unwrap(), "two runs differ");

    let mut z = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let names: Vec<String> = z.file_names().map(String::from).collect();
    assert_eq!(z.len(), files.len(), "{names:?}");
    for (i, (name, data)) in files.iter().enumerate() {
        let mut f = z.by_index(i).unwrap();
        assert_eq!(f.name(), *name);
        assert_eq!(f.compression(), zip::CompressionMethod::Deflated);
        let mut got = Vec::new();
        f.read_to_end(&mut got).unwrap();
        assert_eq!(&got, data, "{name}");
    }
    std::fs::remove_dir_all(&tmp).unwrap();
}

#[test]
fn an_empty_or_missing_folder_is_an_error() {
    let tmp = std::env::temp_dir().join(format!("astsmc-package-empty-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    for dir in [tmp.clone(), tmp.join("missing")] {
        let o = Command::new(env!("CARGO_BIN_EXE_fmu-meta"))
            .arg("package")
            .args([&dir, &tmp.join("x.fmu")])
            .output()
            .unwrap();
        assert!(!o.status.success(), "{} packaged", dir.display());
        assert!(!tmp.join("x.fmu").exists());
    }
    std::fs::remove_dir_all(&tmp).unwrap();
}
