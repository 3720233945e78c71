//! `sandswim tradeoff`: a ladder of cheap floor runs (0.55 s, ≈ 0.2–1 s of wall time each)
//! with a vacuum rung. Every number of `tradeoff.csv` is checked against the runs' own
//! `summary.json` (the errors are computed from the runs, not typed), the reference has error 0,
//! a rung can swap the medium (the vacuum rung), the chart labels each point, sharded + `--collect` gives the same table, a rung without its run directory is kept from the earlier table (and only when its overrides match), and bad study files
//! exit 2 naming the field.

use std::path::Path;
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

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn base() -> String {
    std::env::current_dir()
        .unwrap()
        .join("configs/floor.toml")
        .display()
        .to_string()
        .replace('\\', "/")
}

fn study(dir: &Path, extra: &str) -> String {
    let text = format!(
        r#"base = "{}"
set = ["time.duration_s=0.55", "controller.ramp_s=0.05", "controller.frequency_hz=4.0"]
reference = "fine"
{extra}
[[rungs]]
name = "coarse"
set = ["time.dt_s=1e-4"]

[[rungs]]
name = "fine"
set = ["time.dt_s=2.5e-5"]

[[rungs]]
name = "medium dt"
set = ["time.dt_s=5e-5"]

[[rungs]]
name = "vacuum"
set = ['medium={{ kind = "vacuum" }}', "gravity_m_s2=[0.0, 0.0, 0.0]", "time.dt_s=1e-4"]
"#,
        base()
    );
    let p = dir.join("t.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn read(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rd = csv::Reader::from_path(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let h = rd.headers().unwrap().iter().map(String::from).collect();
    let rows = rd
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (h, rows)
}

fn summary(dir: &Path, i: usize) -> serde_json::Value {
    let p = dir.join(format!("run-{i:03}/summary.json"));
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn tradeoff_table_is_computed_from_the_runs_and_charted() {
    let dir = tempfile::tempdir().unwrap();
    let file = study(dir.path(), "");
    let out = dir.path().join("out");
    let o = sandswim(&["tradeoff", &file, "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (h, rows) = read(&out.join("tradeoff.csv"));
    let c = |n: &str| {
        h.iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    assert_eq!(rows.len(), 4);
    let num = |r: &[String], n: &str| r[c(n)].parse::<f64>().unwrap();
    let eta_ref = summary(&out, 1)["eta"].as_f64().unwrap();
    let v_ref = summary(&out, 1)["forward_speed_m_s"].as_f64().unwrap();
    // On an isotropic-friction floor this gait barely moves (η ≈ −1e-3): small, but not 0,
    // so relative errors are defined.
    assert!(
        eta_ref.abs() > 1e-4 && v_ref.abs() > 1e-5,
        "η_ref = {eta_ref}, v_ref = {v_ref}"
    );
    for (i, r) in rows.iter().enumerate() {
        let sm = summary(&out, i);
        assert_eq!(r[c("name")], ["coarse", "fine", "medium dt", "vacuum"][i]);
        assert_eq!(r[c("reference")], (i == 1).to_string());
        assert_eq!(r[c("completed")], "true", "{r:?}");
        // Printed with 7 significant digits: agree with the summary to 1e-6 relative.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs().max(1e-12);
        let eta = sm["eta"].as_f64().unwrap();
        assert!(close(num(r, "eta"), eta), "{r:?}");
        assert!(close(
            num(r, "wall_s_per_sim_s"),
            sm["wall_s_per_sim_s"].as_f64().unwrap()
        ));
        assert!(close(
            num(r, "rel_err_eta"),
            (eta - eta_ref) / eta_ref.abs()
        ));
        let v = sm["forward_speed_m_s"].as_f64().unwrap();
        assert!(close(num(r, "rel_err_speed"), (v - v_ref) / v_ref.abs()));
        assert!(close(num(r, "dt_s"), sm["dt_s"].as_f64().unwrap()));
    }
    assert_eq!(
        num(&rows[1], "rel_err_eta"),
        0.0,
        "the reference's own error"
    );
    // A rung may swap the medium as a whole table.
    let media: Vec<&str> = rows.iter().map(|r| r[c("medium")].as_str()).collect();
    assert_eq!(media, ["floor", "floor", "floor", "vacuum"]);

    let svg = std::fs::read_to_string(out.join("tradeoff.svg")).unwrap();
    for label in ["0: coarse", "2: medium dt", "1: reference"] {
        assert!(svg.contains(label), "no label '{label}' in the chart");
    }
    assert!(std::fs::metadata(out.join("tradeoff.png")).unwrap().len() > 1000);

    // Shards into one directory, then --collect: the same table but for wall time.
    let shared = dir.path().join("shared");
    for shard in ["0/2", "1/2"] {
        let o = sandswim(&["tradeoff", &file, "--out", s(&shared), "--shard", shard]);
        assert_eq!(o.status.code(), Some(0), "{shard}: {}", stderr(&o));
        assert!(
            !shared.join("tradeoff.csv").exists(),
            "a shard writes no table"
        );
    }
    let o = sandswim(&["tradeoff", &file, "--out", s(&shared), "--collect"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (h2, rows2) = read(&shared.join("tradeoff.csv"));
    assert_eq!(h2, h);
    let keep = |rows: &[Vec<String>]| -> Vec<Vec<String>> {
        rows.iter()
            .map(|r| {
                [
                    "name",
                    "eta",
                    "forward_speed_m_s",
                    "rel_err_eta",
                    "rel_err_speed",
                ]
                .iter()
                .map(|n| r[c(n)].clone())
                .collect()
            })
            .collect()
    };
    assert_eq!(keep(&rows2), keep(&rows), "sharded ladder differs");

    // A rung whose run directory is gone is kept from the table already there (the way a rung
    // is added to a committed chart whose expensive runs were not kept), and says so; its
    // numbers are the recorded ones, bit for bit as written.
    std::fs::remove_dir_all(shared.join("run-002")).unwrap();
    let o = sandswim(&["tradeoff", &file, "--out", s(&shared), "--collect"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("rung 2 ('medium dt') has no run-002/"),
        "{}",
        stderr(&o)
    );
    let (h3, rows3) = read(&shared.join("tradeoff.csv"));
    assert_eq!(h3, h);
    let measured = |r: &Vec<String>| -> Vec<String> {
        [
            "name",
            "dt_s",
            "wall_time_s",
            "eta",
            "forward_speed_m_s",
            "rel_err_eta",
        ]
        .iter()
        .map(|n| r[c(n)].clone())
        .collect()
    };
    for (a, b) in rows3.iter().zip(&rows2) {
        assert_eq!(measured(a), measured(b), "a kept row changed");
    }
    let sources: Vec<&str> = rows3.iter().map(|r| r[c("source")].as_str()).collect();
    assert_eq!(
        sources,
        [
            "run-000/summary.json",
            "run-001/summary.json",
            "an earlier tradeoff.csv",
            "run-003/summary.json"
        ]
    );
    // A rung changed since (other overrides) is not matched by the old row: it must be run.
    let changed = std::fs::read_to_string(&file)
        .unwrap()
        .replace("time.dt_s=5e-5", "time.dt_s=6e-5");
    let changed_file = dir.path().join("changed.toml");
    std::fs::write(&changed_file, changed).unwrap();
    let o = sandswim(&[
        "tradeoff",
        s(&changed_file),
        "--out",
        s(&shared),
        "--collect",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("rung 2 ('medium dt') has no summary"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_scene_gets_a_dt_ladder_and_bad_studies_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    let text = std::fs::read_to_string("configs/floor.toml")
        .unwrap()
        .replace("../robots/sandfish7.urdf", "builtin:sandfish7")
        .replace("duration_s = 3.5", "duration_s = 0.3")
        .replace("dt_s = 1e-5", "dt_s = 5e-5");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("ladder");
    let o = sandswim(&["tradeoff", s(&scene), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (h, rows) = read(&out.join("tradeoff.csv"));
    let dt = h.iter().position(|x| x == "dt_s").unwrap();
    let dts: Vec<f64> = rows.iter().map(|r| r[dt].parse().unwrap()).collect();
    assert_eq!(
        dts,
        [2.5e-5, 5e-5, 1e-4, 2e-4],
        "dt/2 (reference), dt, 2dt, 4dt"
    );

    let cases = [
        (
            "reference = \"fine\"",
            "reference = \"nope\"",
            "reference = 'nope'",
        ),
        (
            "reference = \"fine\"",
            "reference = \"fine\"\nbogus = 1",
            "bogus",
        ),
    ];
    for (from, to, needle) in cases {
        let f = study(dir.path(), "");
        let text = std::fs::read_to_string(&f).unwrap().replace(from, to);
        std::fs::write(&f, text).unwrap();
        let extra = to;
        let o = sandswim(&["tradeoff", &f, "--out", s(&dir.path().join("bad"))]);
        assert_eq!(o.status.code(), Some(2), "{extra}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{needle}: {}", stderr(&o));
    }
    let f = study(dir.path(), "");
    let text = std::fs::read_to_string(&f)
        .unwrap()
        .replace("name = \"medium dt\"", "name = \"coarse\"");
    std::fs::write(&f, text).unwrap();
    let o = sandswim(&["tradeoff", &f, "--out", s(&dir.path().join("bad"))]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("used twice"), "{}", stderr(&o));
    // A rung's overrides are checked before anything runs.
    let f = study(dir.path(), "");
    let text = std::fs::read_to_string(&f)
        .unwrap()
        .replace("time.dt_s=5e-5", "time.dtt_s=5e-5");
    std::fs::write(&f, text).unwrap();
    let o = sandswim(&["tradeoff", &f, "--out", s(&dir.path().join("bad2"))]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("dtt_s"), "{}", stderr(&o));
    assert!(!dir.path().join("bad2/run-000").exists(), "nothing ran");
}
