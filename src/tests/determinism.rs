//! Guards determinism (SPEC sections 7 and 9): records are a pure function of (world,
//! parameters, seed), whatever the thread count, batch size or instance order, and a golden
//! hash pins a small batch's records.

use super::{run_cpu, Setup};
use amnav_engine::batch::Batch;
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::world::embedded;
use amnav_engine::progress::Progress;
use amnav_kernel::layout::TrialRecord;
use amnav_kernel::rng::Fnv1a;

/// sparse6 and dense12 under every preset, 6 seeds each, 2 trials of at most 4,000 decisions.
fn mixed_batch() -> Batch {
    let worlds = vec![embedded("sparse6").unwrap(), embedded("dense12").unwrap()];
    let params: Vec<Params> = Preset::ALL
        .iter()
        .map(|&p| {
            let mut params = Params::preset(p);
            params.trials = 2;
            params.max_decisions = 4000;
            params
        })
        .collect();
    Batch::grid(worlds, params, 6)
}

fn run(batch: &Batch) -> Vec<TrialRecord> {
    run_cpu(
        &batch.compile().unwrap(),
        &[],
        &Progress::silent(),
        Setup::default(),
    )
    .records
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn one_thread_and_two_threads_agree() {
    let batch = mixed_batch();
    let one = in_pool(1, || run(&batch));
    let two = in_pool(2, || run(&batch));
    assert_eq!(
        bytemuck::cast_slice::<_, u8>(&one),
        bytemuck::cast_slice::<_, u8>(&two)
    );
}

#[test]
fn shuffled_order_and_smaller_batches_agree() {
    let batch = mixed_batch();
    let whole = run(&batch);
    let stride = 2;
    // A fixed shuffle: every 7th instance, wrapping.
    let n = batch.jobs.len();
    let order: Vec<usize> = (0..n).map(|i| i * 7 % n).collect();
    assert_ne!(n % 7, 0, "the shuffle is a permutation");
    let shuffled = Batch {
        jobs: order.iter().map(|&i| batch.jobs[i]).collect(),
        ..batch.clone()
    };
    let got = run(&shuffled);
    for (k, &i) in order.iter().enumerate() {
        assert_eq!(
            got[k * stride..(k + 1) * stride],
            whole[i * stride..(i + 1) * stride],
            "instance {i}"
        );
    }
    // Each instance alone.
    for i in [0, 5, 17, n - 1] {
        let alone = Batch {
            jobs: vec![batch.jobs[i]],
            ..batch.clone()
        };
        assert_eq!(
            run(&alone)[..],
            whole[i * stride..(i + 1) * stride],
            "instance {i} alone"
        );
    }
}

#[test]
fn golden_hash_of_a_small_batch() {
    let records = run(&mixed_batch());
    // Over every field of every record, in the order `TrialRecord::fields` lists them, as
    // little-endian words, each record followed by its two words of padding: the bytes of
    // the record's layout before its counters became one nested struct (and before its first
    // word of padding became `contacts`, 0 for a robot alone), so the hash did not move with
    // those changes. It changes only in a commit that says why the model's results changed.
    let mut h = Fnv1a::new();
    for r in &records {
        for (_, v) in r.fields() {
            h.write(&(v as u32).to_le_bytes());
        }
        h.write(&[0; 8]);
    }
    assert_eq!(h.finish(), 2_166_491_738, "golden hash of the mixed batch");
    assert_eq!(records.len(), 36 * 2);
    let reached = records
        .iter()
        .filter(|r| r.outcome == amnav_kernel::layout::OUTCOME_REACHED)
        .count();
    let timeouts = records
        .iter()
        .filter(|r| r.outcome == amnav_kernel::layout::OUTCOME_TIMEOUT)
        .count();
    assert!(
        reached > 0 && timeouts > 0 && reached + timeouts == 72,
        "{reached} reached, {timeouts} timeouts"
    );
}

#[test]
fn a_resumed_run_goes_on_as_if_never_stopped() {
    // Two trials, then two more from the states they ended with, equal one run of four.
    let mut params = Params {
        max_decisions: 4000,
        trials: 4,
        ..Params::default()
    };
    let world = embedded("sparse6").unwrap();
    let whole = Batch::seeds(world.clone(), params.clone(), 0..12);
    let keep = Setup {
        keep_states: true,
        ..Setup::default()
    };
    let straight = run_cpu(&whole.compile().unwrap(), &[], &Progress::silent(), keep);
    params.trials = 2;
    let first = Batch::seeds(world, params, 0..12);
    let halfway = run_cpu(&first.compile().unwrap(), &[], &Progress::silent(), keep);
    let mut rest = whole.compile().unwrap();
    rest.resume(&halfway.states);
    let then = run_cpu(&rest, &[], &Progress::silent(), keep);
    for i in 0..12 {
        let r = |o: &amnav_engine::batch::Outcome, t: usize| o.records[i * o.stride + t];
        assert_eq!(r(&halfway, 0), r(&straight, 0));
        assert_eq!(r(&halfway, 1), r(&straight, 1));
        assert_eq!(
            r(&then, 0),
            TrialRecord::default(),
            "the resumed run writes only its trials"
        );
        assert_eq!(r(&then, 2), r(&straight, 2), "seed {i}, trial 3");
        assert_eq!(r(&then, 3), r(&straight, 3), "seed {i}, trial 4");
        assert_eq!(then.states[i], straight.states[i]);
    }
    assert!(straight
        .records
        .iter()
        .any(|r| r.counts.target_punishments > 0));
}

#[test]
fn noise_and_dropout_change_the_readings_and_only_when_asked() {
    let world = embedded("sparse6").unwrap();
    let records = |noise: f64, dropout: f64| {
        let params = Params {
            noise,
            dropout,
            trials: 1,
            max_decisions: 4000,
            ..Params::default()
        };
        run(&Batch::seeds(world.clone(), params, 0..24))
    };
    let clean = records(0.0, 0.0);
    let noisy = records(0.03, 0.0);
    assert_ne!(clean, noisy, "noise changes the trials");
    assert_eq!(noisy, records(0.03, 0.0), "the same noise each time");
    // Every ray returns nothing: no sensor ever fires, so every obstacle punishment is for a
    // collision, which a robot that sees warns it of.
    let blind = records(0.0, 1.0);
    assert!(blind
        .iter()
        .all(|r| r.counts.obstacle_punishments == r.counts.collisions));
    assert!(blind.iter().any(|r| r.counts.collisions > 0));
    assert!(clean
        .iter()
        .any(|r| r.counts.obstacle_punishments > r.counts.collisions));
}
