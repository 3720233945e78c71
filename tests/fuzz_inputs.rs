//! Fuzzing the input readers (property tests with proptest): the URDF loader (and its STL
//! reader), the scene parser with `--set` overrides, the bed spec (TOML) and bed file
//! readers and the LAMMPS data reader. Fact: **every malformed input ends in a typed error** (`Error::Input`, or `Io` for
//! a path), never a panic, a hang or an unbounded allocation.
//!
//! Inputs: random mutations (bit flips, byte sets, inserts, deletes, duplicated and spliced
//! ranges, truncation, numbers swapped for hostile ones: 0, −1, NaN, inf, 1e308, 20-digit
//! integers) of the seed corpus in `tests/fuzz_corpus/` (the shipped robots, the mesh, the
//! scenes, the bed specs, a 12-grain bed file and LAMMPS file cut from the peer bed). The bed reader gets
//! the mutations both as they are (the checksum refuses almost all) and **re-sealed** (the
//! checksum recomputed after mutating, so the parser behind it is reached), plus targeted
//! classes: every truncation, wrong version, wrong endianness. A panic fails the property
//! (proptest shrinks it to a minimal input). A hang shows as a test that does not finish. An
//! allocation: a counting global allocator records the largest single request, which must stay
//! below `ALLOC_LIMIT` (64 MiB; every seed is < 11 kB, so anything near it is a length taken
//! from the input and trusted).
//!
//! Cases per target: `SANDSWIM_FUZZ_CASES` (default 2000: a few seconds in all on the 2-core
//! dev machine, inside the CI budget; the recorded long runs are in FUZZING.md).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use sandswim::medium::dem::lammps::read_lammps_bytes;
use sandswim::medium::dem::{Bed, BedSpec};
use sandswim::robot::{mesh, urdf};
use sandswim::scene::LoadedScene;
use sandswim::Error;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Largest single allocation any fuzz input may cause.
const ALLOC_LIMIT: usize = 64 << 20;

struct Counting;
static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        LARGEST.fetch_max(l.size(), Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        LARGEST.fetch_max(new, Ordering::Relaxed);
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

thread_local! {
    /// Inputs of the current target that were accepted (Ok), for the report.
    static ACCEPTED: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// What a target ran: "N inputs (K accepted) in T s".
struct Report(std::time::Instant);

impl Report {
    fn start() -> Report {
        ACCEPTED.with(|a| a.set(0));
        Report(std::time::Instant::now())
    }
    fn print(&self, target: &str) {
        let ok = ACCEPTED.with(|a| a.get());
        eprintln!(
            "fuzz {target}: {} mutated inputs ({ok} accepted as valid) in {:.1} s",
            cases(),
            self.0.elapsed().as_secs_f64()
        );
    }
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn corpus(dir: &str) -> Vec<(String, Vec<u8>)> {
    let d = root().join("tests/fuzz_corpus").join(dir);
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(&d)
        .unwrap_or_else(|e| panic!("{}: {e}", d.display()))
        .map(|e| e.unwrap().path())
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect();
    out.sort();
    assert!(!out.is_empty(), "empty corpus {dir}");
    out
}

fn cases() -> u32 {
    std::env::var("SANDSWIM_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000)
}

fn runner() -> TestRunner {
    TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    })
}

/// Numbers a hostile file would put where a number goes.
const HOSTILE: [&str; 12] = [
    "0",
    "-1",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "99999999999999999999",
    "18446744073709551616",
    "",
];

#[derive(Clone, Debug)]
enum Mutation {
    Flip {
        at: usize,
        bit: u8,
    },
    Set {
        at: usize,
        byte: u8,
    },
    Insert {
        at: usize,
        bytes: Vec<u8>,
    },
    Delete {
        at: usize,
        len: usize,
    },
    Duplicate {
        at: usize,
        len: usize,
        to: usize,
    },
    Splice {
        seed: usize,
        at: usize,
        len: usize,
        to: usize,
    },
    Number {
        at: usize,
        which: usize,
    },
    Truncate {
        at: usize,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let pos = any::<usize>();
    prop_oneof![
        (pos, 0u8..8).prop_map(|(at, bit)| Mutation::Flip { at, bit }),
        (pos, any::<u8>()).prop_map(|(at, byte)| Mutation::Set { at, byte }),
        (pos, prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        (pos, 1usize..64).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (pos, 1usize..256, pos).prop_map(|(at, len, to)| Mutation::Duplicate { at, len, to }),
        (any::<usize>(), pos, 1usize..256, pos).prop_map(|(seed, at, len, to)| Mutation::Splice {
            seed,
            at,
            len,
            to
        }),
        (pos, 0..HOSTILE.len()).prop_map(|(at, which)| Mutation::Number { at, which }),
        pos.prop_map(|at| Mutation::Truncate { at }),
    ]
}

/// Applies `muts` to `b`; `seeds` are the corpus files a splice takes bytes from.
fn apply(mut b: Vec<u8>, muts: &[Mutation], seeds: &[(String, Vec<u8>)]) -> Vec<u8> {
    for m in muts {
        let n = b.len();
        match m {
            Mutation::Flip { at, bit } if n > 0 => b[at % n] ^= 1 << bit,
            Mutation::Set { at, byte } if n > 0 => b[at % n] = *byte,
            Mutation::Insert { at, bytes } => {
                let at = at % (n + 1);
                b.splice(at..at, bytes.iter().copied());
            }
            Mutation::Delete { at, len } if n > 0 => {
                let at = at % n;
                b.drain(at..(at + len).min(n));
            }
            Mutation::Duplicate { at, len, to } if n > 0 => {
                let at = at % n;
                let part: Vec<u8> = b[at..(at + len).min(n)].to_vec();
                let to = to % (n + 1);
                b.splice(to..to, part);
            }
            Mutation::Splice { seed, at, len, to } => {
                let s = &seeds[seed % seeds.len()].1;
                if !s.is_empty() {
                    let at = at % s.len();
                    let part = &s[at..(at + len).min(s.len())];
                    let to = to % (n + 1);
                    b.splice(to..to, part.iter().copied());
                }
            }
            Mutation::Number { at, which } if n > 0 => {
                // the run of number characters at or after `at`
                let is_num = |c: u8| c.is_ascii_digit() || b"+-.eE".contains(&c);
                if let Some(start) = (at % n..n).find(|&i| b[i].is_ascii_digit()) {
                    let mut s = start;
                    while s > 0 && is_num(b[s - 1]) {
                        s -= 1;
                    }
                    let mut e = start;
                    while e < n && is_num(b[e]) {
                        e += 1;
                    }
                    b.splice(s..e, HOSTILE[*which].bytes());
                }
            }
            Mutation::Truncate { at } => b.truncate(at % (n + 1)),
            _ => {}
        }
    }
    b
}

fn mutations() -> impl Strategy<Value = (usize, Vec<Mutation>)> {
    (any::<usize>(), prop::collection::vec(mutation(), 1..8))
}

/// The property every target shares: Ok, or a typed input error with a message; and no
/// allocation above the limit.
fn typed<T>(r: Result<T, Error>, what: &str) -> Result<(), TestCaseError> {
    let largest = LARGEST.swap(0, Ordering::Relaxed);
    ACCEPTED.with(|a| a.set(a.get() + r.is_ok() as u64));
    prop_assert!(
        largest <= ALLOC_LIMIT,
        "{what}: an allocation of {largest} bytes"
    );
    if let Err(e) = r {
        prop_assert!(
            matches!(e, Error::Input(_) | Error::Io { .. }),
            "{what}: not an input error: {e:?}"
        );
        prop_assert!(!e.to_string().is_empty());
    }
    Ok(())
}

/// Runs `check` on mutations of the seeds in `dir`, returning how many inputs ran.
fn fuzz(dir: &str, check: impl Fn(&str, Vec<u8>) -> Result<(), TestCaseError>) -> u32 {
    let seeds = corpus(dir);
    // the seeds themselves first
    for (name, b) in &seeds {
        check(name, b.clone()).unwrap_or_else(|e| panic!("seed {name}: {e}"));
    }
    let report = Report::start();
    runner()
        .run(&mutations(), |(k, muts)| {
            let (name, b) = &seeds[k % seeds.len()];
            check(name, apply(b.clone(), &muts, &seeds))
        })
        .unwrap_or_else(|e| panic!("{dir}: {e}"));
    report.print(dir);
    cases()
}

fn urdf_check(name: &str, bytes: Vec<u8>) -> Result<(), TestCaseError> {
    // Meshes resolve against robots/ (the seeds' home), so the wedge's STL is read too.
    let src = root().join("robots").join(name);
    let text = String::from_utf8_lossy(&bytes);
    typed(urdf::load_str(&text, &src), name)
}

#[test]
fn urdf_loader_never_panics() {
    let n = fuzz("urdf", urdf_check);
    assert!(n > 0);
}

#[test]
fn stl_reader_never_panics() {
    // read_stl's errors are plain text (the URDF loader types them, naming file and link)
    let n = fuzz("stl", |name, b| {
        typed(mesh::read_stl(&b).map_err(Error::input), name)
    });
    assert!(n > 0);
}

/// `--set` keys: every scene field, and malformed paths.
const KEYS: &[&str] = &[
    "name",
    "gravity_m_s2",
    "robot.urdf",
    "robot.position_m",
    "robot.heading_deg",
    "robot.joint_angles_rad.j3",
    "robot.momentum_projection",
    "servo.kp",
    "servo.kd",
    "servo.max_torque_n_m",
    "servo.max_speed_rad_s",
    "servo.deadband_rad",
    "servo.joints.j1.kp",
    "controller.kind",
    "controller.frequency_hz",
    "controller.periods_on_body",
    "controller.amplitude_over_wavelength",
    "controller.joint_amplitude_rad",
    "controller.ramp_s",
    "controller.rate_hz",
    "controller.command",
    "controller.timeout_s",
    "controller.latency_ticks",
    "controller.file",
    "controller.interpolation",
    "controller.loop",
    "medium.kind",
    "medium.mu",
    "medium.k",
    "medium.bed",
    "medium.bed_spec",
    "medium.bed_replicate",
    "medium.threads",
    "medium.verlet_skin",
    "medium.pair_precision",
    "medium.burial_depth_m",
    "medium.mu_body_particle",
    "time.duration_s",
    "time.dt_s",
    "output.sample_hz",
    "output.frames_hz",
    "time",
    "robot",
    "a..b",
    ".",
    "",
    "x.y.z",
    "time.dt_s.x",
];

const VALUES: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "true",
    "[1, 2]",
    "[0, 0]",
    "[1e9, 1e9]",
    "[]",
    "{ a = 1 }",
    "\"s\"",
    "builtin:sandfish7",
    "builtin:nope",
    "dem",
    "vacuum",
    "wave",
    "process",
    "",
    "99999999999999999999",
    "[\"python3\"]",
    "[[[[[[1]]]]]]",
    "=",
];

fn set_strategy() -> impl Strategy<Value = Vec<String>> {
    let one = prop_oneof![
        (0..KEYS.len(), 0..VALUES.len()).prop_map(|(k, v)| format!("{}={}", KEYS[k], VALUES[v])),
        (0..KEYS.len(), prop::collection::vec(any::<u8>(), 0..12)).prop_map(|(k, v)| format!(
            "{}={}",
            KEYS[k],
            String::from_utf8_lossy(&v)
        )),
        prop::collection::vec(any::<u8>(), 0..24)
            .prop_map(|v| String::from_utf8_lossy(&v).into_owned()),
    ];
    prop::collection::vec(one, 0..5)
}

#[test]
fn scene_parser_with_overrides_never_panics() {
    let seeds = corpus("scene");
    let base = Some(root().join("configs"));
    for (name, b) in &seeds {
        // every seed parses (the sweep file is not a scene: a typed error)
        let r = LoadedScene::from_str(&String::from_utf8_lossy(b), name, base.clone(), &[]);
        assert!(r.is_ok() || name == "paper-frequency.toml", "{name}: {r:?}");
    }
    let report = Report::start();
    runner()
        .run(
            &(
                any::<usize>(),
                prop::collection::vec(mutation(), 0..6),
                set_strategy(),
            ),
            |(k, muts, sets)| {
                let (name, b) = &seeds[k % seeds.len()];
                let text = apply(b.clone(), &muts, &seeds);
                let text = String::from_utf8_lossy(&text);
                typed(
                    LoadedScene::from_str(&text, name, base.clone(), &sets),
                    name,
                )
            },
        )
        .unwrap_or_else(|e| panic!("scene: {e}"));
    report.print("scene (mutations + --set)");
}

/// Recomputes the bed file's trailing checksum (FNV-1a of all bytes before it).
fn reseal(mut b: Vec<u8>) -> Vec<u8> {
    if b.len() >= 8 {
        let end = b.len() - 8;
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for &x in &b[..end] {
            h = (h ^ x as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
        b[end..].copy_from_slice(&h.to_le_bytes());
    }
    b
}

fn bed_seed() -> Vec<u8> {
    std::fs::read(root().join("tests/fuzz_corpus/bed/small.bed")).unwrap()
}

#[test]
fn bed_seed_is_the_lammps_seed_and_loads() {
    let bed = Bed::from_bytes(&bed_seed(), "small.bed").unwrap();
    assert_eq!(bed.states.len(), 12);
    let lmp = std::fs::read(root().join("tests/fuzz_corpus/lammps/small.data")).unwrap();
    let from_lammps = read_lammps_bytes(&lmp, [true, true], "small.data").unwrap();
    assert_eq!(bed.states, from_lammps.states);
}

/// Regenerates `tests/fuzz_corpus/bed/small.bed` from the LAMMPS seed (run by hand).
#[test]
#[ignore]
fn regenerate_bed_seed() {
    let lmp = std::fs::read(root().join("tests/fuzz_corpus/lammps/small.data")).unwrap();
    let bed = read_lammps_bytes(&lmp, [true, true], "tests/fuzz_corpus/lammps/small.data");
    bed.unwrap()
        .save(&root().join("tests/fuzz_corpus/bed/small.bed"))
        .unwrap();
}

#[test]
fn bed_reader_never_panics() {
    let seeds = corpus("bed");
    let report = Report::start();
    runner()
        .run(&(mutations(), any::<bool>()), |((k, muts), sealed)| {
            let (name, b) = &seeds[k % seeds.len()];
            let mut input = apply(b.clone(), &muts, &seeds);
            if sealed {
                input = reseal(input);
            }
            typed(Bed::from_bytes(&input, name), name)
        })
        .unwrap_or_else(|e| panic!("bed: {e}"));
    report.print("bed (half re-sealed)");
}

/// The classes the issue names, each refused with its own message.
#[test]
fn bed_reader_refuses_truncated_wrong_version_wrong_endianness_corrupt() {
    let b = bed_seed();
    for cut in 0..b.len() {
        let e = Bed::from_bytes(&b[..cut], "cut").unwrap_err();
        assert!(matches!(e, Error::Input(_)), "cut {cut}: {e}");
        let e = Bed::from_bytes(&reseal(b[..cut].to_vec()), "cut").unwrap_err();
        assert!(matches!(e, Error::Input(_)), "resealed cut {cut}: {e}");
    }
    // wrong version (the u32 after the magic)
    let mut v = b.clone();
    v[8..12].copy_from_slice(&2u32.to_le_bytes());
    let e = Bed::from_bytes(&reseal(v), "v2").unwrap_err().to_string();
    assert!(e.contains("format version 2"), "{e}");
    // wrong endianness: every integer and float byte-swapped, as a big-endian writer would
    let mut be = b.clone();
    let hl = u64::from_le_bytes(b[16..24].try_into().unwrap()) as usize;
    be[8..12].reverse();
    be[16..24].reverse();
    let mut at = 24 + hl;
    while at + 8 <= be.len() {
        be[at..at + 8].reverse();
        at += 8;
    }
    let e = Bed::from_bytes(&be, "big-endian").unwrap_err().to_string();
    assert!(e.contains("format version 16777216"), "{e}");
    // a big-endian file that claims version 1 (only the version left little-endian)
    be[8..12].copy_from_slice(&1u32.to_le_bytes());
    let e = Bed::from_bytes(&reseal(be), "big-endian")
        .unwrap_err()
        .to_string();
    assert!(e.contains("header length"), "{e}");
    // corrupted: one bit flipped in the particle data
    let mut c = b.clone();
    let k = b.len() - 20;
    c[k] ^= 0x10;
    let e = Bed::from_bytes(&c, "flip").unwrap_err().to_string();
    assert!(e.contains("checksum"), "{e}");
    // the same, re-sealed, with a NaN radius: refused by the state check
    let mut n = b.clone();
    let last_radius = b.len() - 8 - 16;
    n[last_radius..last_radius + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let e = Bed::from_bytes(&reseal(n), "nan").unwrap_err().to_string();
    assert!(e.contains("non-finite"), "{e}");
}

#[test]
fn bed_spec_reader_never_panics() {
    let n = fuzz("bed_spec", |name, b| {
        typed(BedSpec::from_toml(&String::from_utf8_lossy(&b), name), name)
    });
    assert!(n > 0);
}

#[test]
fn lammps_reader_never_panics() {
    let n = fuzz("lammps", |name, b| {
        typed(read_lammps_bytes(&b, [true, true], name), name)
    });
    assert!(n > 0);
}

/// A gzip bomb (a small file inflating far beyond any bed) is refused at the cap without
/// inflating the rest: checked with a 1 MiB cap on 4 MiB of spaces (≈ 4 kB compressed); the
/// production cap is `MAX_TEXT_BYTES` (2 GiB), too slow to inflate in a test.
#[test]
fn lammps_gzip_bomb_is_refused_at_the_cap() {
    use sandswim::medium::dem::lammps::read_lammps_bytes_capped;
    use std::io::Write;
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    enc.write_all(&vec![b' '; 4 << 20]).unwrap();
    let gz = enc.finish().unwrap();
    assert!(gz.len() < 64 << 10);
    LARGEST.store(0, Ordering::Relaxed);
    let e = read_lammps_bytes_capped(&gz, [true, true], "bomb.gz", 1 << 20).unwrap_err();
    assert!(
        e.to_string().contains("decompresses to more than 1 MiB"),
        "{e}"
    );
    // a string grown to the cap doubles at most once past it
    assert!(LARGEST.load(Ordering::Relaxed) <= 4 << 20);
}

// ---- the checkpoint reader ----

/// The scene of the checkpoint seed: the paper robot on the 12-grain seed bed (paths relative
/// to the crate root, where tests run, so the committed seed works on any machine).
const CHECKPOINT_SEED_SCENE: &str = r#"name = "ckpt-seed"
[robot]
urdf = "builtin:sandfish7"
[controller]
kind = "wave"
frequency_hz = 1.0
periods_on_body = 1.0
joint_amplitude_rad = 0.5
ramp_s = 0.01
[medium]
kind = "dem"
bed = "small.bed"
burial_depth_m = 0.0
[time]
duration_s = 1.0
dt_s = 1e-5
"#;

fn checkpoint_seed_scene() -> LoadedScene {
    LoadedScene::from_str(
        CHECKPOINT_SEED_SCENE,
        "ckpt-seed",
        Some(PathBuf::from("tests/fuzz_corpus/bed")),
        &[],
    )
    .unwrap()
}

/// Regenerates `tests/fuzz_corpus/checkpoint/dem12.ckpt` (run by hand): the seed scene after
/// 30 steps, as the runner writes it.
#[test]
#[ignore]
fn regenerate_checkpoint_seed() {
    let mut sim = sandswim::setup::build(&checkpoint_seed_scene())
        .unwrap()
        .sim;
    let mut metrics = sandswim::metrics::Metrics::new(None, 0.0);
    let mut midline = sandswim::output::midline::MidlineRecorder::new(sim.dt());
    metrics.record_com(0.0, sim.com());
    midline.maybe_record(&sim);
    for _ in 0..30 {
        sim.step().unwrap();
        metrics.record_com(sim.time(), sim.com());
    }
    let (mut m, mut ml) = (Vec::new(), Vec::new());
    metrics.save_state(&mut m);
    midline.save_state(&mut ml);
    let s = checkpoint_seed_scene();
    let ck = sandswim::checkpoint::Checkpoint {
        sandswim_version: env!("CARGO_PKG_VERSION").into(),
        source: s.source.clone(),
        base_dir: Some("tests/fuzz_corpus/bed".into()),
        text: s.text.clone(),
        overrides: vec![],
        robot_hash: "0".into(),
        bed_hash: None,
        steps: sim.steps(),
        every_s: 1e-4,
        wall_s: 0.5,
        timeseries_len: 100,
        metrics: m,
        midline: ml,
        frames: None,
        sim: sim.save_state().unwrap(),
    };
    let dir = root().join("tests/fuzz_corpus/checkpoint");
    std::fs::create_dir_all(&dir).unwrap();
    ck.write(&dir.join("dem12.ckpt")).unwrap();
}

/// The whole read side of a resume: parse the file, parse its scene, restore the simulation
/// (rapier's snapshot, the DEM particles and lists, servos) and the recorders.
fn read_checkpoint(
    sim: &mut sandswim::sim::Simulation,
    b: &[u8],
    name: &str,
) -> sandswim::Result<()> {
    use sandswim::binio::Reader;
    let ck = sandswim::checkpoint::Checkpoint::from_bytes(b, name)?;
    ck.scene()?;
    sim.restore_state(&ck.sim)?;
    let bad = |w: &str| Error::input(format!("{name}: {w}"));
    sandswim::metrics::Metrics::new(None, 0.0)
        .restore_state(&mut Reader::new(&ck.metrics))
        .ok_or_else(|| bad("metrics"))?;
    sandswim::output::midline::MidlineRecorder::new(1e-5)
        .restore_state(&mut Reader::new(&ck.midline), sim.links().len())
        .ok_or_else(|| bad("midline"))?;
    Ok(())
}

#[test]
fn checkpoint_reader_never_panics() {
    let seeds = corpus("checkpoint");
    let sim = std::cell::RefCell::new(
        sandswim::setup::build(&checkpoint_seed_scene())
            .unwrap()
            .sim,
    );
    for (name, b) in &seeds {
        read_checkpoint(&mut sim.borrow_mut(), b, name)
            .unwrap_or_else(|e| panic!("seed {name}: {e}"));
    }
    let report = Report::start();
    runner()
        .run(&(mutations(), any::<bool>()), |((k, muts), sealed)| {
            let (name, b) = &seeds[k % seeds.len()];
            let mut input = apply(b.clone(), &muts, &seeds);
            if sealed {
                input = reseal(input);
            }
            typed(read_checkpoint(&mut sim.borrow_mut(), &input, name), name)
        })
        .unwrap_or_else(|e| panic!("checkpoint: {e}"));
    report.print("checkpoint (half re-sealed)");
}

/// Truncated, wrong version, wrong endianness, corrupted: each refused with its message.
#[test]
fn checkpoint_reader_refuses_truncated_wrong_version_wrong_endianness_corrupt() {
    use sandswim::checkpoint::Checkpoint;
    let b = std::fs::read(root().join("tests/fuzz_corpus/checkpoint/dem12.ckpt")).unwrap();
    let mut sim = sandswim::setup::build(&checkpoint_seed_scene())
        .unwrap()
        .sim;
    read_checkpoint(&mut sim, &b, "seed").unwrap();
    let cuts: Vec<usize> = (0..64).chain((64..b.len()).step_by(61)).collect();
    for &cut in &cuts {
        let e = Checkpoint::from_bytes(&b[..cut], "cut").unwrap_err();
        assert!(matches!(e, Error::Input(_)), "cut {cut}: {e}");
        let e = read_checkpoint(&mut sim, &reseal(b[..cut].to_vec()), "cut").unwrap_err();
        assert!(matches!(e, Error::Input(_)), "resealed cut {cut}: {e}");
    }
    // (the next version, which this build cannot know)
    let next = sandswim::checkpoint::VERSION + 1;
    let mut v = b.clone();
    v[8..12].copy_from_slice(&next.to_le_bytes());
    let e = Checkpoint::from_bytes(&reseal(v), "next")
        .unwrap_err()
        .to_string();
    assert!(e.contains(&format!("format version {next}")), "{e}");
    let mut be = b.clone();
    be[8..12].reverse();
    let e = Checkpoint::from_bytes(&be, "big-endian")
        .unwrap_err()
        .to_string();
    let swapped = u32::from_be_bytes(sandswim::checkpoint::VERSION.to_le_bytes());
    assert!(e.contains(&format!("format version {swapped}")), "{e}");
    let mut c = b.clone();
    let k = b.len() / 2;
    c[k] ^= 0x10;
    let e = Checkpoint::from_bytes(&c, "flip").unwrap_err().to_string();
    assert!(e.contains("checksum"), "{e}");
    let e = Checkpoint::from_bytes(b"SANDBED\0", "bed")
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a sandswim checkpoint"), "{e}");
}
