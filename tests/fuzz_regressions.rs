//! Every input a fuzzer once crashed on (`tests/fuzz-regressions/`, named
//! `<target>-<what it found>`), replayed through the fuzz harness
//! (`fuzz/harness.rs`): none may panic again.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

#[path = "../fuzz/harness.rs"]
mod harness;

#[test]
fn saved_fuzzer_crashes_stay_fixed() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let mut replayed = 0;
    for entry in std::fs::read_dir(&dir).expect("tests/fuzz-regressions") {
        let path = entry.expect("list").path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let input = std::fs::read(&path).expect("read");
        let outcome = if name.starts_with("obj-") {
            harness::obj(&input)
        } else if name.starts_with("raster-") {
            harness::raster(&input)
        } else {
            panic!("{name}: name it obj-... or raster-...");
        };
        println!("{name}: {outcome}");
        replayed += 1;
    }
    assert!(replayed > 0);
}
