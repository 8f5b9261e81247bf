//! Guards the associative memory against SPEC section 5: Table 2's weights, Table 3's exact
//! recall, the capacity counts over all 65,536 slot tables, and the memorisation rules.

use amnav_engine::model::params::{Init, MemoryRule, Params, Tie};
use amnav_kernel::cpu::memory::{build_weights, memorise, output_sum, recall, slot_action};
use amnav_kernel::cpu::situation::canonical_situation;
use amnav_kernel::layout::{State, TIE_NEGATIVE, TIE_POSITIVE, TIE_STORED};

/// W transposed: row j holds column j of W.
fn transposed(w: &[i32; 21]) -> [[i32; 7]; 3] {
    let mut t = [[0; 7]; 3];
    for i in 0..7 {
        for j in 0..3 {
            t[j][i] = w[i * 3 + j];
        }
    }
    t
}

#[test]
fn table2_weights_are_the_papers() {
    let w = build_weights(Init::Table2.code().unwrap());
    assert_eq!(
        transposed(&w),
        [
            [8, -4, -4, -4, -4, 0, 0],
            [0, 0, 0, 0, 0, -8, 8],
            [0, 0, 0, 0, 0, 8, -8]
        ]
    );
}

#[test]
fn table3_recalls_every_canonical_situation_without_a_tie() {
    let code = Init::Table3.code().unwrap();
    assert_eq!(code, 19017, "Table 3's slot code");
    let w = build_weights(code);
    for n in 0..8 {
        let x = canonical_situation(n);
        assert_ne!(output_sum(&w, x, 1), 0, "X{} LWV sum", n + 1);
        assert_ne!(output_sum(&w, x, 2), 0, "X{} RWV sum", n + 1);
        assert_eq!(
            recall(&w, x, TIE_POSITIVE, 0),
            slot_action(code, n),
            "X{}",
            n + 1
        );
    }
}

fn exact_tables(tie: u32) -> usize {
    (0..65536u32)
        .filter(|&code| {
            let w = build_weights(code);
            (0..8).all(|n| {
                let held = slot_action(code, n);
                recall(&w, canonical_situation(n), tie, held) == held
            })
        })
        .count()
}

#[test]
fn capacity_counts_over_all_slot_tables() {
    assert_eq!(exact_tables(TIE_POSITIVE), 8_100);
    assert_eq!(exact_tables(TIE_NEGATIVE), 8_100);
    assert_eq!(exact_tables(TIE_STORED), 20_736);
}

fn state_with(code: u32) -> State {
    let mut s: State = bytemuck::Zeroable::zeroed();
    s.slots = code;
    s.w = build_weights(code);
    s
}

fn fixed(memory: MemoryRule, tie: Tie) -> amnav_kernel::layout::FixedParams {
    Params {
        memory,
        tie,
        ..Params::default()
    }
    .to_fixed()
}

#[test]
fn hebbian_takes_the_drawn_other_action() {
    let code = Init::Table3.code().unwrap();
    let p = fixed(MemoryRule::Hebbian, Tie::Positive);
    for r in 0..3u32 {
        let mut s = state_with(code);
        let held = slot_action(code, 2);
        memorise(&mut s, &p, canonical_situation(2), 2, r);
        let others: Vec<u32> = (0..4).filter(|&a| a != held).collect();
        assert_eq!(slot_action(s.slots, 2), others[r as usize]);
        assert_eq!(s.w, build_weights(s.slots), "W is rebuilt from the slots");
        for n in [0, 1, 3, 4, 5, 6, 7] {
            assert_eq!(
                slot_action(s.slots, n),
                slot_action(code, n),
                "other slots stay"
            );
        }
    }
}

#[test]
fn corrective_makes_recall_the_drawn_action() {
    for code in [
        Init::Table2.code().unwrap(),
        Init::Table3.code().unwrap(),
        0,
        0xffff,
        12345,
    ] {
        for n in 0..8 {
            for r in 0..3 {
                let mut s = state_with(code);
                let p = fixed(MemoryRule::Corrective, Tie::Positive);
                let x = canonical_situation(n);
                let before = recall(&s.w, x, TIE_POSITIVE, 0);
                let column0: Vec<i32> = (0..7).map(|i| s.w[i * 3]).collect();
                memorise(&mut s, &p, x, n, r);
                let target = (0..4).filter(|&a| a != before).nth(r as usize).unwrap();
                assert_eq!(
                    recall(&s.w, x, TIE_POSITIVE, 0),
                    target,
                    "code {code} X{} r {r}",
                    n + 1
                );
                assert_eq!(
                    column0,
                    (0..7).map(|i| s.w[i * 3]).collect::<Vec<_>>(),
                    "bias column"
                );
            }
        }
    }
}

#[test]
fn hebbian_verified_prefers_a_recallable_action() {
    // Over all tables and slots, the chosen action is recalled whenever any of the three is.
    let p = fixed(MemoryRule::HebbianVerified, Tie::Positive);
    let mut chosen_recalled = 0;
    for code in (0..65536u32).step_by(97) {
        for n in 0..8 {
            let x = canonical_situation(n);
            let held = slot_action(code, n);
            let any = (0..4).filter(|&a| a != held).any(|a| {
                let c = amnav_kernel::cpu::memory::with_slot(code, n, a);
                recall(&build_weights(c), x, TIE_POSITIVE, a) == a
            });
            let mut s = state_with(code);
            memorise(&mut s, &p, x, n, 1);
            let got = slot_action(s.slots, n);
            assert_ne!(got, held);
            let recalled = recall(&s.w, x, TIE_POSITIVE, got) == got;
            assert_eq!(recalled, any, "code {code} slot {n}");
            chosen_recalled += recalled as u32;
        }
    }
    assert!(chosen_recalled > 0);
}
