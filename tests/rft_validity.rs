//! Where RFT must not be used, the program says so (issue 23, item 3): the swim-fitted laws
//! (configs/rft-swim-plastic6mm.toml, rft-swim3-plastic6mm.toml) carry the range of gaits,
//! depths and robots on which their η was checked against the DEM (`[validity]`, from the
//! held-out tables of docs/rft.md); a run outside it is warned at the start and in summary.json, naming the range, and a law
//! without a range says that it has none. The facts checked: the warning appears exactly
//! when a value leaves the committed range, and it reaches the summary.

use sandswim::medium::rft::CoefficientFile;
use sandswim::run::{run_scene, RunOptions};
use sandswim::scene::LoadedScene;
use std::path::Path;

const SCENE: &str = "configs/paper-rft-rod-ends.toml";
/// The committed swim-fitted laws (file names relative to configs/): fitted to one swim, and
/// to three.
const SWIM_LAWS: [&str; 2] = ["rft-swim-plastic6mm.toml", "rft-swim3-plastic6mm.toml"];

/// The RFT-law warnings of the paper scene with `law`, buried at `depth`, with `set` on top.
fn validity_warnings(law: &str, depth: f64, set: &[&str]) -> Vec<String> {
    let mut all = vec![
        format!("medium.coefficients=\"{law}\""),
        format!("medium.burial_depth_m={depth}"),
    ];
    all.extend(set.iter().map(|s| s.to_string()));
    let scene = LoadedScene::from_file(Path::new(SCENE), &all).unwrap();
    sandswim::setup::build(&scene)
        .unwrap()
        .warnings
        .into_iter()
        .filter(|w| w.contains("RFT law"))
        .collect()
}

/// The training gait at the middle of the depth range, and each end of each range, is
/// silent; 20 % outside an end of a range, or another robot, gives one warning naming that
/// range.
#[test]
fn runs_outside_the_validated_range_are_warned_by_name() {
    for law in SWIM_LAWS {
        outside_warned(law);
    }
}

fn outside_warned(law: &str) {
    let file = CoefficientFile::load(&Path::new("configs").join(law)).unwrap();
    let v = file
        .validity
        .unwrap_or_else(|| panic!("{law} has a [validity] table"));
    let lo = |r: [f64; 2]| r[0];
    let hi = |r: [f64; 2]| r[1];
    let mid = 0.5 * (lo(v.burial_depth_m) + hi(v.burial_depth_m));
    assert!(
        validity_warnings(law, mid, &[]).is_empty(),
        "{law}: the training gait"
    );
    let corners = [
        format!("controller.frequency_hz={}", lo(v.frequency_hz)),
        format!("controller.frequency_hz={}", hi(v.frequency_hz)),
        format!("controller.periods_on_body={}", lo(v.periods_on_body)),
        format!("controller.periods_on_body={}", hi(v.periods_on_body)),
        format!(
            "controller.amplitude_over_wavelength={}",
            lo(v.amplitude_over_wavelength)
        ),
        format!(
            "controller.amplitude_over_wavelength={}",
            hi(v.amplitude_over_wavelength)
        ),
        format!("medium.burial_depth_m={}", lo(v.burial_depth_m)),
        format!("medium.burial_depth_m={}", hi(v.burial_depth_m)),
    ];
    for c in &corners {
        let w = validity_warnings(law, mid, &[c.as_str()]);
        assert!(w.is_empty(), "{law} {c}: {w:?}");
    }
    let outside = [
        (
            format!("controller.frequency_hz={}", 1.2 * hi(v.frequency_hz)),
            "frequency",
        ),
        (
            format!("controller.frequency_hz={}", 0.8 * lo(v.frequency_hz)),
            "frequency",
        ),
        (
            format!("controller.periods_on_body={}", 1.2 * hi(v.periods_on_body)),
            "ξ",
        ),
        (
            format!(
                "controller.amplitude_over_wavelength={}",
                1.2 * hi(v.amplitude_over_wavelength)
            ),
            "A/λ",
        ),
        (
            format!("medium.burial_depth_m={}", 0.8 * lo(v.burial_depth_m)),
            "burial depth",
        ),
        (
            "robot.urdf=\"../robots/variants/sandfish7_skin.urdf\"".to_string(),
            "robot \"sandfish7_skin\"",
        ),
    ];
    for (set, what) in &outside {
        let w = validity_warnings(law, mid, &[set.as_str()]);
        assert_eq!(w.len(), 1, "{law} {set}: {w:?}");
        assert!(
            w[0].contains(what) && w[0].contains("validated on"),
            "{set}: {}",
            w[0]
        );
    }
}

/// The warning is in summary.json, where a sweep's reader finds it; a law fitted to drags
/// only (no `[validity]`) says it has no validated range.
#[test]
fn the_warning_reaches_the_summary_and_an_unvalidated_law_says_so() {
    let dir = std::env::temp_dir().join(format!("sandswim-rft-validity-{}", std::process::id()));
    let run = |set: &[&str]| {
        let mut all: Vec<String> = vec!["time.duration_s=0.01".into(), "time.dt_s=1e-3".into()];
        all.extend(set.iter().map(|s| s.to_string()));
        let scene = LoadedScene::from_file(Path::new(SCENE), &all).unwrap();
        run_scene(&scene, &dir, &RunOptions::default()).unwrap();
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        json["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap().to_string())
            .filter(|w| w.contains("RFT law"))
            .collect::<Vec<_>>()
    };
    let w = run(&[
        "medium.coefficients=\"rft-swim-plastic6mm.toml\"",
        "medium.burial_depth_m=0.05",
        "controller.frequency_hz=4.0",
    ]);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("frequency 4 Hz"), "{}", w[0]);
    let w = run(&[]);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("no [validity] table"), "{}", w[0]);
    let _ = std::fs::remove_dir_all(&dir);
}
