//! A fuzzer that runs on the stable toolchain: random and mutated inputs
//! for the harness of `fuzz/harness.rs` (the same one the cargo-fuzz targets
//! use), with a seed corpus, for a given time, each execution under
//! `catch_unwind`; crashing inputs are saved. It has no coverage feedback;
//! instead an input joins the corpus when it gives an outcome (an error
//! message with its numbers taken out, or a loaded-mesh shape) not seen
//! before, which steers it through the loader's error paths.
//!
//! ```text
//! cargo run --profile test --example fuzz -- obj    --seconds 900
//! cargo run --profile test --example fuzz -- raster --seconds 900 --seed 7
//! ```
//!
//! `--replay FILE` runs one saved input, uncaught, and prints its outcome;
//! with `FUZZ_OUTCOMES=1` every new outcome is printed.
//! Options: `--seconds N` (default 60), `--seed N` (default: the clock),
//! `--corpus DIR` (repeatable; default `models/` and `../shared/models`, for
//! the OBJ target), `--crashes DIR` (default `target/fuzz-crashes`),
//! `--max-len N` (default 65536). The test profile is optimised with
//! overflow checks and debug assertions on, as a fuzzer wants.

#[path = "../fuzz/harness.rs"]
mod harness;

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// splitmix64: small, fast, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Numbers and tokens that break loaders.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "0.5",
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "1e39",
    "-1e39",
    "3.4028235e38",
    "1e-45",
    "1e-30",
    "1e30",
    "1e7",
    "99999999999",
    "-99999999999",
    "4294967296",
    "4294967295",
    "-2147483648",
    "1.",
    ".5",
    "1e",
    "-",
    "+1",
    "0x10",
    "1_0",
    "",
    "1/",
    "1//",
    "//1",
    "1/1/1/1",
    "/",
    "1//-1",
    "-1/-1/-1",
];

/// Whole lines worth inserting into an OBJ (and, after a NUL, an MTL).
const LINES: &[&str] = &[
    "v 0 0 0",
    "v 1 0 0",
    "v 0 1 0",
    "v 1 1 1 0",
    "v 1e30 1e30 1e30",
    "v 0 0 0 1e-30",
    "vn 0 0 1",
    "vn 0 0 0",
    "vt 0 0",
    "f 1 2 3",
    "f 1 2 3 4",
    "f -1 -2 -3",
    "f 1//1 2//1 3//1",
    "f 1/1/1 2/1/1 3/1/1",
    "f 1 1 1",
    "f 1 2 1 2",
    "f 1 2",
    "f",
    "fo 1 2 3",
    "usemtl red",
    "usemtl",
    "mtllib a.mtl",
    "mtllib a.mtl b.mtl",
    "g group",
    "s 1",
    "# comment",
    "\0newmtl red\nKd 1 0 0\nKs 0.5\nNs 10",
    "newmtl red",
    "Kd 1 nan 0",
    "Ka 1",
    "Ns -1",
    "Ks spectral x.rfl",
];

/// One random mutation of `data`, OBJ-aware where that helps.
fn mutate(rng: &mut Rng, data: &mut Vec<u8>, corpus: &[Vec<u8>], max_len: usize) {
    match rng.below(11) {
        // Flip a bit.
        0 if !data.is_empty() => {
            let i = rng.below(data.len());
            data[i] ^= 1 << rng.below(8);
        }
        // Set a byte to a random or a structural value.
        1 if !data.is_empty() => {
            let i = rng.below(data.len());
            data[i] = *rng.pick(&[
                0u8, b'\n', b' ', b'/', b'-', b'#', b'.', b'e', 0xff, b'f', b'v',
            ]) ^ if rng.below(4) == 0 {
                rng.next() as u8
            } else {
                0
            };
        }
        // Insert random bytes.
        2 => {
            let at = rng.below(data.len() + 1);
            let n = 1 + rng.below(16);
            let bytes: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            data.splice(at..at, bytes);
        }
        // Delete a range.
        3 if !data.is_empty() => {
            let at = rng.below(data.len());
            let n = 1 + rng.below((data.len() - at).min(64));
            data.drain(at..at + n);
        }
        // Duplicate a range.
        4 if !data.is_empty() => {
            let at = rng.below(data.len());
            let n = 1 + rng.below((data.len() - at).min(256));
            let copy = data[at..at + n].to_vec();
            let to = rng.below(data.len() + 1);
            data.splice(to..to, copy);
        }
        // Truncate (a file cut short).
        5 if !data.is_empty() => {
            let at = rng.below(data.len());
            data.truncate(at);
        }
        // Splice with another corpus entry.
        6 if !corpus.is_empty() => {
            let other = rng.pick(corpus);
            let from = rng.below(other.len() + 1);
            let n = rng.below(other.len() - from + 1).min(1024);
            let at = rng.below(data.len() + 1);
            data.splice(at..at, other[from..from + n].iter().copied());
        }
        // Replace a whitespace-separated token by a nasty number.
        7 | 8 => replace_token(rng, data),
        // Insert a whole line.
        9 => {
            let line_starts: Vec<usize> = std::iter::once(0)
                .chain(
                    data.iter()
                        .enumerate()
                        .filter(|(_, &b)| b == b'\n')
                        .map(|(i, _)| i + 1),
                )
                .collect();
            let at = *rng.pick(&line_starts);
            let mut line = rng.pick(LINES).as_bytes().to_vec();
            line.push(b'\n');
            data.splice(at..at, line);
        }
        // Raw random bytes overwriting a window (raster inputs are binary).
        _ => {
            if data.is_empty() {
                data.extend((0..64).map(|_| rng.next() as u8));
            } else {
                let at = rng.below(data.len());
                let n = (1 + rng.below(8)).min(data.len() - at);
                for b in &mut data[at..at + n] {
                    *b = rng.next() as u8;
                }
            }
        }
    }
    data.truncate(max_len);
}

fn replace_token(rng: &mut Rng, data: &mut Vec<u8>) {
    let is_sep = |b: u8| b == b' ' || b == b'\n' || b == b'\t' || b == b'\r';
    let tokens: Vec<(usize, usize)> = {
        let mut out = Vec::new();
        let mut start = None;
        for (i, &b) in data.iter().enumerate() {
            match (start, is_sep(b)) {
                (None, false) => start = Some(i),
                (Some(s), true) => {
                    out.push((s, i));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            out.push((s, data.len()));
        }
        out
    };
    if tokens.is_empty() {
        return;
    }
    let (s, e) = *rng.pick(&tokens);
    let with = rng.pick(NUMBERS).as_bytes().to_vec();
    data.splice(s..e, with);
}

/// The seed corpus: every `.obj` (with the `.mtl` files it names appended
/// after a NUL, as the harness expects) under `dirs`, cut to `max_len` at a
/// line end.
fn load_corpus(dirs: &[PathBuf], max_len: usize) -> Vec<Vec<u8>> {
    let mut files = Vec::new();
    let mut stack: Vec<PathBuf> = dirs.to_vec();
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            eprintln!("fuzz: cannot read corpus folder {}", dir.display());
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "obj") {
                files.push(path);
            }
        }
    }
    files.sort();
    let mut corpus = Vec::new();
    for path in files {
        let Ok(mut bytes) = std::fs::read(&path) else {
            continue;
        };
        if bytes.len() > max_len {
            let cut = bytes[..max_len]
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(max_len, |i| i + 1);
            bytes.truncate(cut);
        }
        let mtl = path.with_extension("mtl");
        if let Ok(m) = std::fs::read(&mtl) {
            bytes.push(0);
            bytes.extend(m);
            bytes.truncate(max_len);
        }
        corpus.push(bytes);
    }
    corpus
}

/// A stable name for an input: FNV-1a.
fn fnv(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

struct Settings {
    target: String,
    seconds: u64,
    seed: u64,
    corpus: Vec<PathBuf>,
    crashes: PathBuf,
    max_len: usize,
    replay: Option<PathBuf>,
}

fn parse_args() -> Result<Settings, String> {
    let mut args = std::env::args().skip(1);
    let target = args.next().ok_or("usage: fuzz <obj|raster> [--seconds N] [--seed N] [--corpus DIR]... [--crashes DIR] [--max-len N]")?;
    if target != "obj" && target != "raster" {
        return Err(format!("unknown target `{target}` (obj or raster)"));
    }
    let clock = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(1, |d| d.as_nanos() as u64);
    let mut s = Settings {
        target,
        seconds: 60,
        seed: clock,
        corpus: Vec::new(),
        crashes: PathBuf::from("target/fuzz-crashes"),
        max_len: 65536,
        replay: None,
    };
    while let Some(flag) = args.next() {
        let value = args.next().ok_or(format!("{flag} needs a value"))?;
        let number = || value.parse::<u64>().map_err(|e| format!("{flag}: {e}"));
        match flag.as_str() {
            "--seconds" => s.seconds = number()?,
            "--seed" => s.seed = number()?,
            "--max-len" => s.max_len = number()? as usize,
            "--corpus" => s.corpus.push(PathBuf::from(&value)),
            "--crashes" => s.crashes = PathBuf::from(&value),
            "--replay" => s.replay = Some(PathBuf::from(&value)),
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    if s.corpus.is_empty() && s.target == "obj" {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        s.corpus = vec![root.join("models"), root.join("../shared/models")];
    }
    Ok(s)
}

fn main() -> std::process::ExitCode {
    let settings = match parse_args() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("fuzz: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    let run: fn(&[u8]) -> String = if settings.target == "obj" {
        harness::obj
    } else {
        harness::raster
    };
    if let Some(path) = &settings.replay {
        return match std::fs::read(path) {
            Ok(input) => {
                println!("{}", run(&input));
                std::process::ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("fuzz: {}: {e}", path.display());
                std::process::ExitCode::from(2)
            }
        };
    }
    let mut rng = Rng(settings.seed);
    let mut corpus = load_corpus(&settings.corpus, settings.max_len);
    // Raster inputs are binary: seed with a few random ones.
    for n in [0usize, 8, 32, 64, 128, 256] {
        corpus.push((0..n).map(|_| rng.next() as u8).collect());
    }
    let seeds = corpus.len();
    // Panics are expected here: record them instead of printing each one.
    let last_panic = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    {
        let last_panic = last_panic.clone();
        std::panic::set_hook(Box::new(move |info| {
            if let Ok(mut m) = last_panic.lock() {
                *m = info.to_string();
            }
        }));
    }
    let mut outcomes: HashSet<String> = HashSet::new();
    let show_outcomes = std::env::var_os("FUZZ_OUTCOMES").is_some();
    let (mut execs, mut crashes, mut slow) = (0u64, 0u64, 0u64);
    let mut crash_kinds: HashSet<String> = HashSet::new();
    let start = Instant::now();
    let deadline = start + Duration::from_secs(settings.seconds);
    let mut next_report = start + Duration::from_secs(60);
    println!(
        "fuzz {}: seed {}, {} seed inputs, {} s",
        settings.target, settings.seed, seeds, settings.seconds
    );
    while Instant::now() < deadline {
        // Every 8th execution runs a seed as it is; the rest are mutants
        // of 1 to 4 stacked mutations.
        let mut input = rng.pick(&corpus).clone();
        if execs % 8 != 0 {
            for _ in 0..1 + rng.below(4) {
                mutate(&mut rng, &mut input, &corpus, settings.max_len);
            }
        }
        let t0 = Instant::now();
        let result = std::panic::catch_unwind(|| run(&input));
        let took = t0.elapsed();
        execs += 1;
        match result {
            Ok(outcome) => {
                if show_outcomes && !outcomes.contains(&outcome) {
                    println!("new outcome: {outcome}");
                }
                if outcomes.insert(outcome) && corpus.len() < 10_000 {
                    corpus.push(input.clone());
                }
            }
            Err(_) => {
                crashes += 1;
                let message = last_panic.lock().map(|m| m.clone()).unwrap_or_default();
                let saved = save(&settings.crashes, "crash", &settings.target, &input);
                if crash_kinds.insert(message.lines().next().unwrap_or("").to_string()) {
                    println!("CRASH ({}): {message}", saved.display());
                }
            }
        }
        if took > Duration::from_secs(1) {
            slow += 1;
            let saved = save(&settings.crashes, "slow", &settings.target, &input);
            println!("SLOW {:.1} s ({})", took.as_secs_f64(), saved.display());
        }
        if Instant::now() >= next_report {
            next_report += Duration::from_secs(60);
            println!(
                "  {:>5} s: {execs} execs, {} outcomes, corpus {}, crashes {crashes}",
                start.elapsed().as_secs(),
                outcomes.len(),
                corpus.len()
            );
        }
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "done {}: {execs} executions in {secs:.0} s ({:.0}/s), {} distinct outcomes, corpus {} ({} seeds), {crashes} crashes ({} kinds), {slow} slow (> 1 s)",
        settings.target,
        execs as f64 / secs.max(1e-9),
        outcomes.len(),
        corpus.len(),
        seeds,
        crash_kinds.len()
    );
    if crashes > 0 {
        std::process::ExitCode::from(1)
    } else {
        std::process::ExitCode::SUCCESS
    }
}

/// Saves an input as `<dir>/<kind>-<target>-<hash>`; returns the path.
fn save(dir: &Path, kind: &str, target: &str, input: &[u8]) -> PathBuf {
    let path = dir.join(format!("{kind}-{target}-{:016x}", fnv(input)));
    if let Err(e) = std::fs::create_dir_all(dir).and_then(|()| std::fs::write(&path, input)) {
        eprintln!("fuzz: cannot save {}: {e}", path.display());
    }
    path
}
