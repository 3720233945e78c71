//! The closed-loop example steers: configs/steer.toml runs examples/steer_controller.py (the
//! wave biased by −0.5 × the period-mean heading error, bias ≤ 0.3 rad) on the rigid floor,
//! starting 30° off the target heading 0. Measured over the last wave period (4–5 s): the
//! closed loop holds the mean heading at 2.1°, the open-loop wave (`--open-loop`, the same
//! script with b = 0) at 23.3° (the ramp-in turns it by 8°, then it keeps its direction).
//! Tolerances: < 4° closed (the measured 2.1° plus margin for the oscillation the P loop still
//! has at 3 s, 4.4°), > 15° open (the measured 23° less the same margin) — far apart.

use sandswim::scene::LoadedScene;
use std::path::Path;

/// Mean of the unwrapped `heading_rad` of `timeseries.csv` over `t0 ≤ t ≤ t1` (degrees).
fn mean_heading_deg(csv: &Path, t0: f64, t1: f64) -> f64 {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "heading_rad").unwrap();
    let (mut sum, mut n, mut prev) = (0.0, 0.0, None::<f64>);
    for line in lines {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let h = match prev {
            None => f[col],
            Some(p) => {
                let d = f[col] - p;
                p + d.sin().atan2(d.cos())
            }
        };
        prev = Some(h);
        if f[0] >= t0 && f[0] <= t1 {
            sum += h;
            n += 1.0;
        }
    }
    (sum / n).to_degrees()
}

fn run(open_loop: bool, out: &Path) -> f64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/steer.toml");
    let mut set = vec![];
    if open_loop {
        set.push(
            r#"controller.command=["python3", "../examples/steer_controller.py", "--amplitude", "1.0938", "--frequency", "1.0", "--periods", "1.0", "--ramp", "0.5", "--open-loop"]"#
                .to_string(),
        );
    }
    let scene = LoadedScene::from_file(&path, &set).unwrap();
    sandswim::run::run_scene(&scene, out, &Default::default()).unwrap();
    mean_heading_deg(&out.join("timeseries.csv"), 4.0, 5.0)
}

#[test]
fn steering_controller_brings_the_heading_to_the_target_and_the_open_loop_wave_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let closed = run(false, &dir.path().join("closed"));
    let open = run(true, &dir.path().join("open"));
    eprintln!("mean heading over 4–5 s: closed loop {closed:.2}°, open loop {open:.2}°");
    assert!(closed.abs() < 4.0, "closed loop ends at {closed}°");
    assert!(open > 15.0, "open loop ends at {open}°");
    for f in ["tracking.svg", "tracking.png", "power.svg", "power.png"] {
        let len = std::fs::metadata(dir.path().join("closed").join(f)).map_or(0, |m| m.len());
        assert!(len > 1000, "{f}: {len} bytes");
    }
}
