//! The outputs are read as they are written: a run's `trials.csv` and a trace, written by the
//! report's writers, deserialise as the schema's row types ([`read_csv`]) to the records and
//! decisions the run made; a row that does not fit is refused with its file, line and column.

use crate::report::{trace_csv, trials_csv};
use crate::schema::{names, read_csv, TraceRow, TrialsRow, TRACE, TRIALS};
use amnav_engine::backend::Cpu;
use amnav_engine::batch::{Batch, Engine, RunOptions};
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::world::embedded;
use amnav_kernel::fixed::len_to_metres;
use amnav_kernel::layout::OUTCOME_REACHED;
use std::path::Path;

#[test]
fn trials_csv_reads_back_as_the_records() {
    // Short trials, so that some time out.
    let params = Params::build(Preset::Default, Some(3), &["max_decisions=3000"]).unwrap();
    let batch = Batch::seeds(embedded("sparse6").unwrap(), params, 0..20);
    let options = RunOptions {
        trace: vec![4],
        ..RunOptions::default()
    };
    let outcome = Cpu.run(&batch.compile().unwrap(), &options).unwrap();
    let text = String::from_utf8(trials_csv(&batch, &outcome).unwrap()).unwrap();
    assert!(text.starts_with(&names(&TRIALS).join(",")));
    let rows: Vec<TrialsRow> = read_csv(Path::new("trials.csv"), &text).unwrap();
    assert_eq!(rows.len(), 20 * 3);
    let reached = rows.iter().filter(|r| r.reached()).count();
    assert!(
        reached > 0 && reached < rows.len(),
        "{reached} of {} reached",
        rows.len()
    );
    for r in &rows {
        let record = outcome.record(r.instance, r.trial as usize - 1);
        assert_eq!(r.seed, r.instance as u32);
        assert_eq!(r.decisions, record.decisions);
        assert_eq!(r.reached(), record.outcome == OUTCOME_REACHED);
        assert_eq!(r.collisions, record.counts.collisions);
        assert_eq!(r.retreats, record.counts.retreats);
        assert_eq!(
            r.first_punishment_decision,
            (record.counts.first_punishment != 0).then_some(record.counts.first_punishment)
        );
        assert!((r.path_length_m - len_to_metres(record.path_length() as i64)).abs() < 1e-6);
    }
    let entries = &outcome.traces[&4];
    let trace = String::from_utf8(trace_csv(&batch.params[0], entries)).unwrap();
    assert!(trace.starts_with(&names(&TRACE).join(",")));
    let decisions: Vec<TraceRow> = read_csv(Path::new("trace.csv"), &trace).unwrap();
    assert_eq!(decisions.len(), entries.len());
    for (row, e) in decisions.iter().zip(entries) {
        assert_eq!(
            (row.trial, row.decision),
            (e.trial as usize + 1, e.decision)
        );
        assert!((row.x - len_to_metres(e.x as i64)).abs() < 1e-6);
        assert_eq!(row.situation, Some(e.situation));
    }
    assert!(decisions.iter().any(TraceRow::punished));
}

#[test]
fn a_row_that_does_not_fit_names_its_line_and_column() {
    let header = names(&TRIALS).join(",");
    let text = format!("{header}\n0,0,0,1,reached,12,0,0,0,12,0,0,1.5,0.1,,7\n0,1,1,1,reached,x12,0,0,0,12,0,0,1.5,0.1,,7\n");
    let e = read_csv::<TrialsRow>(Path::new("run/trials.csv"), &text)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("run/trials.csv: line 3: column decisions: "),
        "{e}"
    );
    let e = read_csv::<TraceRow>(Path::new("t.csv"), "trial,decision\n1,1\n")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("t.csv: line 2: ") && e.contains("x_m"), "{e}");
}
