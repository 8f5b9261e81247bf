//! Moving pictures: `trajectory.png` and `swarm.png` decode as looping animations with the
//! frame count and size their data promises, the last frame held; the swarm's samples and
//! frames are the same bytes from the CPU path and the GPU; `amnav render --animate` draws the
//! same files from the folder alone; and one frame is pinned as a golden picture.

use crate::render::amnav;
use std::path::{Path, PathBuf};

const FRAME: u32 = 200;
const SWARM: u32 = 40;

/// Runs sparse6 with `--animate` (a 200-pixel frame, a swarm of 40 of 60 seeds, 2 trials).
fn animated_run(out: &Path, backend: &str) {
    let world = format!("{}/worlds/sparse6.toml", crate::ROOT);
    let o = amnav(&[
        "run",
        "--world",
        &world,
        "--seeds",
        "60",
        "--trials",
        "2",
        "--set",
        "max_decisions=6000",
        "--backend",
        backend,
        "--animate",
        "--frame-size",
        &FRAME.to_string(),
        "--swarm",
        &SWARM.to_string(),
        "--image-size",
        "400",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// An animation as decoded: its size, loop count, frames (RGB) and each frame's delay.
struct Decoded {
    size: (u32, u32),
    plays: u32,
    frames: Vec<Vec<u8>>,
    delays: Vec<(u16, u16)>,
}

fn decode(path: &Path) -> Decoded {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("the animation exists"));
    let mut decoder = png::Decoder::new(file);
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().expect("a PNG");
    let info = reader.info();
    let size = (info.width, info.height);
    let control = *info.animation_control().expect("an animated PNG");
    let mut frames = Vec::new();
    let mut delays = Vec::new();
    for _ in 0..control.num_frames {
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let out = reader.next_frame(&mut buf).expect("a frame");
        assert_eq!((out.width, out.height), size, "every frame is whole");
        let fc = reader.info().frame_control().expect("a frame control");
        delays.push((fc.delay_num, fc.delay_den));
        buf.truncate(out.buffer_size());
        frames.push(buf);
    }
    Decoded {
        size,
        plays: control.num_plays,
        frames,
        delays,
    }
}

fn words(path: &Path) -> Vec<u32> {
    std::fs::read(path)
        .unwrap()
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

/// The trials of a trace file, in order, with their decisions.
fn trace_trials(path: &Path) -> Vec<usize> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut trials: Vec<(String, usize)> = Vec::new();
    for line in text.lines().skip(1) {
        let trial = line.split(',').next().unwrap().to_string();
        match trials.last_mut() {
            Some((t, n)) if *t == trial => *n += 1,
            _ => trials.push((trial, 1)),
        }
    }
    trials.into_iter().map(|(_, n)| n).collect()
}

fn assert_timing(a: &Decoded) {
    assert_eq!(a.plays, 0, "it loops");
    let (last, rest) = a.delays.split_last().unwrap();
    assert_eq!(*last, (2, 1), "the last frame is held two seconds");
    assert!(rest.iter().all(|d| *d == (1, 20)), "20 frames a second");
}

#[test]
fn animations_decode_with_their_frames_and_size() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    animated_run(&out, "cpu");

    // The swarm: a panel per trial, 200 pixels across and 28 of caption above each arena
    // (sparse6 is 10 m square), 12 between panels.
    let swarm = decode(&out.join("swarm.png"));
    assert_eq!(swarm.size, (2 * (FRAME + 1) + 12, 28 + FRAME + 1));
    let s = &summary(&out)["swarm"];
    let (every, frames) = (s["every"].as_u64().unwrap(), s["frames"].as_u64().unwrap());
    assert_eq!(
        (every, frames),
        (30, 200),
        "6,000 decisions in at most 200 samples"
    );
    assert_eq!(s["count"], SWARM);
    // Frames until the last sampled trial has ended, and one more to show it ended.
    let samples = words(&out.join("swarm.bin"));
    assert_eq!(samples.len() as u64, SWARM as u64 * 2 * frames * 4);
    let last_written = samples
        .chunks(4)
        .enumerate()
        .filter(|(_, s)| s[3] == 1)
        .map(|(i, _)| i as u64 % frames)
        .max()
        .unwrap();
    assert_eq!(swarm.frames.len() as u64, (last_written + 2).min(frames));
    assert_timing(&swarm);

    // The trajectory of the traced instance: about 60 frames for its longest trial, each
    // trial's last decision a frame.
    let trajectory = decode(&out.join("trajectory.png"));
    assert_eq!(trajectory.size, (FRAME + 1, 28 + FRAME + 1));
    let trials = trace_trials(&out.join("traces/instance_000000.csv"));
    let longest = *trials.iter().max().unwrap();
    let k = longest.div_ceil(60);
    let expected: usize = trials.iter().map(|n| n.div_ceil(k)).sum();
    assert_eq!(trajectory.frames.len(), expected);
    assert!(trials.iter().map(|n| n.div_ceil(k)).max().unwrap() <= 60);
    assert_timing(&trajectory);

    // Frames differ as the robots move.
    assert_ne!(swarm.frames[0], swarm.frames[swarm.frames.len() - 1]);
    assert_ne!(trajectory.frames[0], trajectory.frames[1]);
}

fn require_gpu() -> bool {
    let found = !amnav::adapters().is_empty();
    if !found && std::env::var("AMNAV_REQUIRE_GPU").as_deref() == Ok("1") {
        panic!("AMNAV_REQUIRE_GPU=1 but no GPU adapter");
    }
    found
}

#[test]
fn the_swarm_is_the_same_from_the_cpu_and_the_gpu() {
    if !require_gpu() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (cpu, gpu) = (tmp.path().join("cpu"), tmp.path().join("gpu"));
    animated_run(&cpu, "cpu");
    animated_run(&gpu, "gpu");
    for file in [
        "swarm.bin",
        "swarm.png",
        "trajectory.png",
        "trials.csv",
        "traces/instance_000000.csv",
    ] {
        assert!(
            std::fs::read(cpu.join(file)).unwrap() == std::fs::read(gpu.join(file)).unwrap(),
            "{file} differs between the CPU path and the GPU"
        );
    }
}

#[test]
fn render_animates_from_the_folder_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    animated_run(&out, "cpu");
    let before: Vec<Vec<u8>> = ["swarm.png", "trajectory.png"]
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap())
        .collect();
    for f in ["swarm.png", "trajectory.png"] {
        std::fs::remove_file(out.join(f)).unwrap();
    }
    let o = amnav(&[
        "render",
        out.to_str().unwrap(),
        "--image-size",
        "400",
        "--animate",
        "--frame-size",
        &FRAME.to_string(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let after: Vec<Vec<u8>> = ["swarm.png", "trajectory.png"]
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap())
        .collect();
    assert!(before == after, "render --animate draws the run's bytes");

    // A run without --animate sampled no swarm: render says so, and draws the trajectory.
    let plain = tmp.path().join("plain");
    crate::render::run_rendered(&plain, &["--seeds", "5", "--trials", "1"]);
    let o = amnav(&["render", plain.to_str().unwrap(), "--animate"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "swarm.png not drawn: the run did not sample its swarm: run it with --animate"
        ),
        "{err}"
    );
    assert!(plain.join("trajectory.png").exists());
    assert!(!plain.join("swarm.png").exists());
}

#[test]
fn bad_animation_flags_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x");
    for (flag, value, reason) in [
        (
            "--frame-size",
            "10",
            "--frame-size: 10 is outside 160 to 2000 pixels",
        ),
        ("--fps", "0", "--fps: 0 is outside 1 to 60 frames a second"),
        (
            "--swarm",
            "0",
            "--swarm: 0 is outside 1 to 100,000 instances",
        ),
    ] {
        let o = amnav(&[
            "run",
            "--world",
            "worlds/sparse6.toml",
            "--seeds",
            "2",
            "--animate",
            flag,
            value,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains(reason));
        assert!(!out.exists());
    }
    // A swarm whose samples would not fit beside the heat map is refused before anything runs.
    let o = amnav(&[
        "run",
        "--world",
        "worlds/sparse6.toml",
        "--seeds",
        "20000",
        "--trials",
        "5",
        "--animate",
        "--swarm",
        "20000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains(
            "--swarm: 20000 instances x 5 trials x 200 samples a trial need 306 MiB, more than 64 MiB"
        ),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!out.exists());
}

/// Frame 30 of a small run's swarm, against `tests/golden/swarm_frame30.png`; the frame drawn
/// (and, when they differ, the golden one) go under `out/golden/`. `AMNAV_BLESS=1` rewrites it.
#[test]
fn a_golden_swarm_frame() {
    let root = PathBuf::from(crate::ROOT);
    let golden = root.join("tests/golden/swarm_frame30.png");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    animated_run(&out, "cpu");
    let swarm = decode(&out.join("swarm.png"));
    let frame = &swarm.frames[30];
    let mut png_bytes = Vec::new();
    {
        let mut e = png::Encoder::new(&mut png_bytes, swarm.size.0, swarm.size.1);
        e.set_color(png::ColorType::Rgb);
        let mut w = e.write_header().unwrap();
        w.write_image_data(frame).unwrap();
    }
    let drawn = root.join("out/golden/swarm_frame30.png");
    std::fs::create_dir_all(drawn.parent().unwrap()).unwrap();
    std::fs::write(&drawn, &png_bytes).unwrap();
    if std::env::var("AMNAV_BLESS").as_deref() == Ok("1") {
        std::fs::write(&golden, &png_bytes).unwrap();
    }
    let expected = decode_still(&golden);
    assert!(
        expected == *frame,
        "frame 30 of swarm.png differs from {} (drawn: {})",
        golden.display(),
        drawn.display()
    );
}

fn decode_still(path: &Path) -> Vec<u8> {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("the golden frame"));
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let out = reader.next_frame(&mut buf).unwrap();
    buf.truncate(out.buffer_size());
    buf
}

/// The rows of column `x` of an RGB frame `width` pixels wide whose colour is `rgb`: their
/// mean, or `None` when there are none.
fn mean_row(frame: &[u8], width: u32, x: u32, rgb: [u8; 3]) -> Option<f64> {
    let rows: Vec<usize> = (0..frame.len() / (3 * width as usize))
        .filter(|&y| {
            let i = (y * width as usize + x as usize) * 3;
            frame[i..i + 3] == rgb
        })
        .collect();
    (!rows.is_empty()).then(|| rows.iter().sum::<usize>() as f64 / rows.len() as f64)
}

/// In crossing the mover goes up x = 5 m from y = 1.5 m, 393 length units (0.3 m/s x 0.02 s,
/// floored) a decision: each frame of swarm.png draws it where it is at the frame's decision,
/// and trajectory.png's frames draw it rising as the robot drives.
#[test]
fn the_pictures_move_the_movers() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let o = amnav(&[
        "run",
        "--world",
        "crossing",
        "--seeds",
        "20",
        "--trials",
        "1",
        "--backend",
        "cpu",
        "--animate",
        "--frame-size",
        "200",
        "--swarm",
        "20",
        "--trace",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A frame of 200 pixels: 20 pixels a metre under a caption of 28; x = 5 m is column 100.
    let row_of = |y: f64| 28.0 + (10.0 - y) * 20.0;
    let obstacle = [190, 190, 190];
    let swarm = decode(&out.join("swarm.png"));
    let every = summary(&out)["swarm"]["every"].as_u64().unwrap();
    let mut checked = 0;
    for (f, frame) in swarm.frames.iter().enumerate() {
        let t = f as u64 * every;
        if t > 1100 {
            break;
        }
        let y = 1.5 + (393 * t) as f64 / 65536.0;
        let at = mean_row(frame, swarm.size.0, 100, obstacle).expect("the mover is drawn");
        assert!(
            (at - row_of(y)).abs() <= 1.5,
            "frame {f}: row {at}, not {}",
            row_of(y)
        );
        checked += 1;
    }
    assert!(checked >= 5, "{checked} frames checked");
    let trajectory = decode(&out.join("trajectory.png"));
    let rows: Vec<f64> = trajectory.frames[..8]
        .iter()
        .map(|f| mean_row(f, trajectory.size.0, 100, obstacle).expect("the mover is drawn"))
        .collect();
    assert!(
        rows.windows(2).all(|w| w[1] < w[0]),
        "the mover rises: {rows:?}"
    );
}

/// In the corridor each robot drives at the other: trajectory.png draws the pictured robot as
/// ever, and its world's other robot as a disc in its own colour (robot 1's orange, or robot
/// 0's taking the pictured robot's) at the other end of the corridor.
#[test]
fn the_trajectory_draws_a_worlds_other_robots_in_their_colours() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let corridor = format!("{}/tests/worlds/corridor.toml", crate::ROOT);
    let o = amnav(&[
        "run",
        "--world",
        &corridor,
        "--seeds",
        "2",
        "--trials",
        "1",
        "--set",
        "max_decisions=3000",
        "--backend",
        "cpu",
        "--animate",
        "--frame-size",
        "400",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trajectory = decode(&out.join("trajectory.png"));
    let (w, first) = (trajectory.size.0 as usize, &trajectory.frames[0]);
    let orange = [213, 94, 0];
    let count = |columns: std::ops::Range<usize>| {
        first
            .chunks_exact(3)
            .enumerate()
            .filter(|(i, p)| columns.contains(&(i % w)) && *p == orange)
            .count()
    };
    let (west, east) = (count(0..w / 2), count(w / 2..w));
    assert!(
        (west > 20 && east == 0) || (east > 20 && west == 0),
        "orange pixels west {west}, east {east}"
    );
}
