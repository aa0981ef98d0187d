//! Bounded runs: a time limit or a cancelled watch ends the pipeline with
//! `Error::Stopped`, which names the step and what it had done, and a watch that does not
//! stop the run changes nothing in its result.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use dualloops::facade::{Error, Options, Pipeline, Step};
use dualloops::mesh::shapes;
use dualloops::watch::{StopReason, Watch};
use dualloops::{DVec3, TriMesh, layout};

fn rounded_box() -> TriMesh {
    shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8)
}

/// The run's error, which must be `Error::Stopped`: its step and message.
fn stopped(result: Result<dualloops::Output, Error>) -> (Step, StopReason, String) {
    match result {
        Err(e @ Error::Stopped { .. }) => {
            let message = e.to_string();
            let Error::Stopped { step, stopped } = e else {
                unreachable!()
            };
            (step, stopped.reason, message)
        }
        Err(e) => panic!("stopped, not {e}"),
        Ok(_) => panic!("stopped, not a layout"),
    }
}

#[test]
fn a_zero_time_limit_stops_after_the_field() {
    let options = Options::default().with_time_limit(Duration::ZERO);
    let (step, reason, message) = stopped(layout(&rounded_box(), &options));
    assert_eq!(step, Step::Field);
    assert_eq!(reason, StopReason::TimeLimit(Duration::ZERO));
    assert_eq!(message, "the field stage stopped at the time limit of 0 s");
}

#[test]
fn a_watch_cancelled_before_the_run_stops_it_at_once() {
    let watch = Watch::new();
    watch.cancel();
    let steps = Arc::new(Mutex::new(Vec::new()));
    let seen = Arc::clone(&steps);
    let result = Pipeline::new(&Options::default())
        .watch(watch)
        .on_step(move |s| seen.lock().unwrap().push(s))
        .run(&rounded_box());
    let (step, reason, _) = stopped(result);
    assert_eq!(reason, StopReason::Cancelled);
    assert_eq!(step, Step::Field);
    // The loops were never started.
    assert_eq!(*steps.lock().unwrap(), [Step::Field]);
}

#[test]
fn cancelling_in_the_greedy_names_the_loops_added_and_the_indicators_left() {
    let watch = Watch::new();
    let canceller = watch.clone();
    let result = Pipeline::new(&Options::default())
        .watch(watch)
        .on_progress(move |p| {
            if p.what == "separation" && p.counts.first().is_some_and(|&(n, _)| n >= 1) {
                canceller.cancel();
            }
        })
        .run(&rounded_box());
    let (step, reason, message) = stopped(result);
    assert_eq!(step, Step::Loops);
    assert_eq!(reason, StopReason::Cancelled);
    assert!(
        message.starts_with("the loops stage cancelled (separation: 1 loops added, "),
        "{message}"
    );
    assert!(message.ends_with(" indicators uncut)"), "{message}");
}

#[test]
fn cancelling_in_the_relaxation_stops_the_optimization_without_a_warning() {
    let watch = Watch::new();
    let canceller = watch.clone();
    let heard = Arc::new(Mutex::new(Vec::new()));
    let log = Arc::clone(&heard);
    let result = Pipeline::new(&Options::default())
        .watch(watch)
        .on_progress(move |p| {
            log.lock().unwrap().push(p.what);
            if p.what == "relaxation" {
                canceller.cancel();
            }
        })
        .run(&rounded_box());
    let (step, _, message) = stopped(result);
    assert_eq!(step, Step::Optimize);
    assert!(message.contains("(relaxation: "), "{message}");
    let heard = heard.lock().unwrap();
    assert!(heard.contains(&"separation") && heard.contains(&"relaxation"));
}

#[test]
fn a_limit_not_reached_changes_nothing() {
    let mesh = shapes::torus(1.0, 0.4, 24, 12);
    let plain = layout(&mesh, &Options::default().with_quad_mesh(true)).expect("a layout");
    let limited = Options::default()
        .with_quad_mesh(true)
        .with_time_limit(Duration::from_secs(24 * 3600));
    let watched = layout(&mesh, &limited).expect("a layout within a day");
    let strip = |o: &dualloops::Output| {
        let mut r = o.report.clone();
        r.timings_s = Default::default();
        r.peak_memory_bytes = None;
        serde_json::to_string(&r).expect("a report")
    };
    assert_eq!(strip(&plain), strip(&watched));
    let positions = |o: &dualloops::Output| o.quads().map(|q| q.positions.clone());
    assert_eq!(positions(&plain), positions(&watched));
}
