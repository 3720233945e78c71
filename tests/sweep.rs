//! `sandswim sweep`: a tiny sweep of short floor runs (0.55 s at dt 5e-5 s, ≈ 0.2 s of wall
//! time each). The table has one row per run with the swept values; the two shards of a shared
//! output directory, merged, give the unsharded table exactly (the runs are deterministic; only
//! wall time differs); bad input exits 2 naming the field; every run draws its midline.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sandswim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sandswim"))
        .args(args)
        .output()
        .expect("binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn sweep_file(dir: &Path, extra: &str) -> String {
    let base = std::env::current_dir().unwrap().join("configs/floor.toml");
    let text = format!(
        r#"base = "{}"
set = ["time.duration_s=0.55", "time.dt_s=5e-5", "controller.ramp_s=0.05"]
{extra}
[[runs]]
set = ["controller.frequency_hz=6.0"]
label = "fast"

[grid]
controller.frequency_hz = [4.0, 5.0]
"#,
        base.display().to_string().replace('\\', "/")
    );
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn read_table(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rd = csv::Reader::from_path(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let h = rd.headers().unwrap().iter().map(String::from).collect();
    let rows = rd
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (h, rows)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn sweep_table_shards_merge_and_midlines() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path(), "");
    let whole = dir.path().join("whole");
    let o = sandswim(&["sweep", &file, "--out", s(&whole)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("run-002"),
        "progress lines: {}",
        stderr(&o)
    );

    let (h, rows) = read_table(&whole.join("sweep.csv"));
    for col in [
        "index",
        "label",
        "controller.frequency_hz",
        "completed",
        "error",
        "forward_speed_m_s",
        "eta",
        "body_lengths_per_cycle",
        "wave_speed_m_s",
        "lateral_speed_m_s",
        "vertical_speed_m_s",
        "mean_abs_torque_n_m",
        "mean_mechanical_power_w",
        "wall_time_s",
        "particles",
    ] {
        assert!(h.iter().any(|c| c == col), "no column {col}: {h:?}");
    }
    let f = h
        .iter()
        .position(|c| c == "controller.frequency_hz")
        .unwrap();
    let eta = h.iter().position(|c| c == "eta").unwrap();
    assert_eq!(rows.len(), 3, "{rows:?}");
    let swept: Vec<(&str, &str, &str)> = rows
        .iter()
        .map(|r| (r[0].as_str(), r[1].as_str(), r[f].as_str()))
        .collect();
    assert_eq!(swept[0], ("0", "fast", "6.0"));
    assert_eq!((swept[1].0, swept[1].2), ("1", "4.0"));
    assert_eq!((swept[2].0, swept[2].2), ("2", "5.0"));
    for r in &rows {
        assert_eq!(r[h.iter().position(|c| c == "completed").unwrap()], "true");
        assert!(
            r[eta].parse::<f64>().is_ok(),
            "eta '{}' (a whole cycle is measured)",
            r[eta]
        );
    }
    for i in 0..3 {
        let run = whole.join(format!("run-{i:03}"));
        assert!(run.join("summary.json").is_file());
        let svg = std::fs::read_to_string(run.join("midline.svg")).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("<polyline"),
            "{}",
            &svg[..200.min(svg.len())]
        );
        assert!(std::fs::metadata(run.join("midline.png")).unwrap().len() > 0);
    }
    assert!(std::fs::metadata(whole.join("sweep.svg")).unwrap().len() > 0);
    assert!(std::fs::metadata(whole.join("sweep.png")).unwrap().len() > 0);

    // Two shards sharing one directory, as a job array would, then merged.
    let shared = dir.path().join("shared");
    for shard in ["0/2", "1/2"] {
        let o = sandswim(&["sweep", &file, "--out", s(&shared), "--shard", shard]);
        assert_eq!(o.status.code(), Some(0), "{shard}: {}", stderr(&o));
    }
    let (_, r0) = read_table(&shared.join("sweep-shard-0-of-2.csv"));
    assert_eq!(
        r0.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(),
        ["0", "2"]
    );
    let merged = dir.path().join("merged");
    let o = sandswim(&["sweep", "merge", s(&shared), "--out", s(&merged)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (hm, rm) = read_table(&merged.join("sweep.csv"));
    assert_eq!(hm, h);
    let wall = h.iter().position(|c| c == "wall_time_s").unwrap();
    let strip = |rows: &[Vec<String>]| -> Vec<Vec<String>> {
        rows.iter()
            .map(|r| {
                let mut r = r.clone();
                r[wall].clear();
                r
            })
            .collect()
    };
    assert_eq!(
        strip(&rm),
        strip(&rows),
        "merged shards differ from the whole sweep"
    );
    assert!(merged.join("sweep.svg").is_file());

    // A shard alone misses run 1; the whole table and the shards together duplicate runs.
    let shard0 = shared.join("sweep-shard-0-of-2.csv");
    let o = sandswim(&["sweep", "merge", s(&shard0), "--out", s(&merged)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("missing run index 1"), "{}", stderr(&o));
    let o = sandswim(&["sweep", "merge", s(&whole), s(&shared), "--out", s(&merged)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("appears twice"), "{}", stderr(&o));
}

#[test]
fn bad_sweep_input_exits_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path(), "");
    let out: PathBuf = dir.path().join("out");
    let o = sandswim(&["sweep", &file, "--out", s(&out), "--shard", "3/2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--shard '3/2'"), "{}", stderr(&o));
    assert!(!out.join("run-000").exists(), "nothing runs on bad input");

    let bad = sweep_file(dir.path(), "metric = \"speed\"");
    let o = sandswim(&["sweep", &bad, "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("metric"), "{}", stderr(&o));

    let bad = sweep_file(dir.path(), "");
    let text = std::fs::read_to_string(&bad)
        .unwrap()
        .replace("controller.frequency_hz = [", "controller.frequncy_hz = [");
    std::fs::write(&bad, text).unwrap();
    let o = sandswim(&["sweep", &bad, "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("frequncy_hz"), "{}", stderr(&o));

    let empty = dir.path().join("empty.toml");
    std::fs::write(&empty, "base = \"x.toml\"\n").unwrap();
    let o = sandswim(&["sweep", s(&empty), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no runs"), "{}", stderr(&o));
}

/// `--jobs 2` runs two runs at a time and writes the same sweep.csv as `--jobs 1`, row for
/// row in run order (all but the wall time), and the same time series in every run: the runs
/// are deterministic and independent, and the table waits for each run in turn. A tiny RFT
/// sweep (the paper scene, 2 s at its dt of 1e-3 s: 0.1–0.2 s of wall time per run).
#[test]
fn two_jobs_write_the_table_of_one() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::env::current_dir()
        .unwrap()
        .join("configs/paper-rft-rod-ends.toml");
    let text = format!(
        r#"base = "{}"
set = ["time.duration_s=2.0"]
[grid]
controller.frequency_hz = [1.0, 2.0, 3.0]
"#,
        base.display().to_string().replace('\\', "/")
    );
    let file = dir.path().join("rft.toml");
    std::fs::write(&file, text).unwrap();
    let mut tables = Vec::new();
    for jobs in ["1", "2"] {
        let out = dir.path().join(format!("jobs{jobs}"));
        let o = sandswim(&["sweep", s(&file), "--out", s(&out), "--jobs", jobs]);
        assert_eq!(o.status.code(), Some(0), "--jobs {jobs}: {}", stderr(&o));
        let (h, mut rows) = read_table(&out.join("sweep.csv"));
        let wall = h.iter().position(|c| c == "wall_time_s").unwrap();
        for r in &mut rows {
            r[wall].clear();
        }
        let series: Vec<String> = (0..3)
            .map(|i| {
                std::fs::read_to_string(out.join(format!("run-{i:03}/timeseries.csv"))).unwrap()
            })
            .collect();
        tables.push((h, rows, series));
    }
    let (h, rows, _) = &tables[0];
    assert_eq!(
        rows.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(),
        ["0", "1", "2"]
    );
    let eta = h.iter().position(|c| c == "eta").unwrap();
    assert!(
        rows.iter().all(|r| r[eta].parse::<f64>().is_ok()),
        "{rows:?}"
    );
    assert_eq!(tables[0], tables[1], "--jobs 2 differs from --jobs 1");
}
