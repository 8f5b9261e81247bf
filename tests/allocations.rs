//! A session's step allocates nothing on the Rust side: this test binary counts every
//! allocation of the process (its own global allocator), so it holds this one test alone.
//!
//! The steps run on a thread of the rayon pool, as a loop does inside `ThreadPool::install`:
//! a parallel pass started from outside the pool goes through rayon's injector queue, which
//! allocates a block of its own every 63 passes (crossbeam's `Injector`), not the session.
//! What is counted is what the pool's threads allocate, the ones that step: the test harness's
//! own threads are not the session's. And each of the pool's threads has stolen work once
//! before the count begins: a thread's first steal registers it with crossbeam's epoch
//! collector (2 KB, once a thread), which on a loaded machine can come late.

use amnav::{Observations, Params, Session, SessionBackend, World};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

/// The system allocator, counting the allocations made through it.
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

/// Counts an allocation made on one of the rayon pool's threads.
fn count() {
    if rayon::current_thread_index().is_some() {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Steps a CPU session of `n` environments over `worlds` `steps` times, resetting the ended
/// episodes in the next step as Gymnasium's autoreset does; the allocations made after the
/// first `warm` steps, and the episodes that ended (so that resets were among the steps).
fn allocations(worlds: Vec<World>, n: usize, warm: u32, steps: u32) -> (u64, usize) {
    let params = Params {
        max_decisions: 60,
        ..Params::default()
    };
    let seeds: Vec<u32> = (0..n as u32).collect();
    let mut session = Session::agent(worlds, &params, &seeds, true, SessionBackend::Cpu).unwrap();
    // The caller's arrays, made once (`Observations` is a set of them, grown by `rows`).
    let mut out = Observations::default();
    out.rows(n);
    let mut actions = vec![0u32; n];
    let mut reset = vec![false; n];
    let (mut before, mut ended) = (0, 0);
    session.reset_into(None, None, &mut out.rows(n)).unwrap();
    for step in 0..warm + steps {
        if step == warm {
            before = ALLOCATIONS.load(Ordering::SeqCst);
        }
        for (i, a) in actions.iter_mut().enumerate() {
            *a = (i as u32 * 7 + step * 3 + (i as u32 * step) % 5) % 4;
        }
        session
            .step_into(&actions, Some(&reset), &mut out.rows(n))
            .unwrap();
        for (i, r) in reset.iter_mut().enumerate() {
            *r = out.terminated[i] || out.truncated[i];
            ended += *r as usize;
        }
    }
    (ALLOCATIONS.load(Ordering::SeqCst) - before, ended)
}

/// Runs parallel passes until every thread of the pool has run a piece of one that it stole.
fn every_thread_steals_once() {
    use rayon::prelude::*;
    let threads = rayon::current_num_threads();
    let seen: Vec<std::sync::atomic::AtomicBool> =
        (0..threads).map(|_| Default::default()).collect();
    let began = std::time::Instant::now();
    while !seen.iter().all(|s| s.load(Ordering::Relaxed)) {
        assert!(
            began.elapsed().as_secs() < 60,
            "a thread of the pool never ran a stolen job"
        );
        (0..threads * 64).into_par_iter().for_each(|_| {
            let i = rayon::current_thread_index().unwrap();
            seen[i].store(true, Ordering::Relaxed);
            std::thread::sleep(std::time::Duration::from_micros(50));
        });
    }
}

#[test]
fn a_sessions_step_allocates_nothing() {
    rayon::scope(|_| every_thread_steals_once());
    let dense12 = World::shipped("dense12").unwrap();
    let crossing = World::shipped("crossing").unwrap();
    for (name, worlds, n) in [
        ("dense12", vec![dense12.clone()], 256),
        ("dense12 and crossing", vec![dense12, crossing.clone()], 256),
        (
            "crossing, 4 robots",
            vec![crossing.with_robots(4).unwrap()],
            256,
        ),
    ] {
        let (made, ended) = rayon::scope(|_| allocations(worlds, n, 30, 300));
        assert!(ended > n, "{name}: {ended} episodes ended");
        assert_eq!(made, 0, "{name}: 300 steps made {made} allocations");
    }
}
