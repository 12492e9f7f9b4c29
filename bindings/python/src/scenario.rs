//! The paper's experiment (§IV), simulated by `hitl-sim`: its time series
//! as arrays, its table as a dict.

use hitl_sim::{LawKind, PaperScenario, Sample, Summary};
use nalgebra::Vector3;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{array, vec3};
use crate::error::{arg, lib, sim};

/// The recorded series of a run, one entry per kept tick.
#[derive(Default)]
struct Series {
    t: Vec<f64>,
    intention: Vec<f64>,
    leader: Vec<f64>,
    reference: Vec<f64>,
    followers: Vec<f64>,
    desired: Vec<f64>,
    error: Vec<f64>,
    error_rotated: Vec<f64>,
    distance_errors: Vec<f64>,
    force: Vec<f64>,
    rate_limited: Vec<bool>,
    fault: Vec<bool>,
}

impl Series {
    fn push(&mut self, s: &Sample<f64>) {
        let v3 = |out: &mut Vec<f64>, v: &Vector3<f64>| out.extend_from_slice(v.as_slice());
        self.t.push(s.t);
        v3(&mut self.intention, &s.intention);
        v3(&mut self.leader, &s.leader);
        v3(&mut self.reference, &s.reference);
        for i in 0..2 {
            v3(&mut self.followers, &s.followers[i]);
            v3(&mut self.desired, &s.desired[i]);
            v3(&mut self.error, &s.error[i]);
            v3(&mut self.error_rotated, &s.error_rotated[i]);
        }
        self.distance_errors.extend_from_slice(&s.distance_errors);
        v3(&mut self.force, &s.force);
        self.rate_limited.push(s.flags.rate_limited != 0);
        self.fault.push(s.flags.fault.is_some());
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let k = self.t.len();
        let d = PyDict::new(py);
        d.set_item("t", array(py, &[k], self.t)?)?;
        for (name, v) in [
            ("intention", self.intention),
            ("leader", self.leader),
            ("reference", self.reference),
            ("force", self.force),
        ] {
            d.set_item(name, array(py, &[k, 3], v)?)?;
        }
        for (name, v) in [
            ("followers", self.followers),
            ("desired", self.desired),
            ("error", self.error),
            ("error_rotated", self.error_rotated),
        ] {
            d.set_item(name, array(py, &[k, 2, 3], v)?)?;
        }
        d.set_item("distance_errors", array(py, &[k, 3], self.distance_errors)?)?;
        d.set_item(
            "rate_limited",
            numpy::PyArray1::from_vec(py, self.rate_limited),
        )?;
        d.set_item("fault", numpy::PyArray1::from_vec(py, self.fault))?;
        Ok(d)
    }
}

/// The table of a run: the columns of the README's tables, in SI units
/// (m, N; fractions, not percent).
fn table<'py>(
    py: Python<'py>,
    s: &Summary<f64>,
    lengths: &[f64; 3],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let rows: [(&str, f64); 17] = [
        ("first_rms", s.first_rms()),
        ("first_peak", s.first_peak()),
        ("later_rms", s.later_rms()),
        ("later_peak", s.later_peak()),
        ("shape_first_rms", s.worst_rotated(|w| w.first.rms())),
        ("distance_peak", s.distance.whole.peak()),
        ("force_rms", s.force.whole.rms()),
        ("force_peak", s.force.whole.peak()),
        ("whole_rms", s.worst(|w| w.whole.rms())),
        ("periodic_rms", s.worst(|w| w.periodic.rms())),
        ("shape_whole_rms", s.worst_rotated(|w| w.whole.rms())),
        (
            "peak_distance_error_per_edge",
            s.peak_relative_distance_error(lengths),
        ),
        ("rate_limited_fraction", s.rate_limited_fraction()),
        ("hand_deviation_rms", s.hand_deviation.whole.rms()),
        ("hand_deviation_peak", s.hand_deviation.whole.peak()),
        ("leader_speed_ratio", s.leader_speed_ratio()),
        ("final_force", s.final_force),
    ];
    for (k, v) in rows {
        d.set_item(k, v)?;
    }
    d.set_item("faults", s.faults)?;
    Ok(d)
}

/// Runs the paper's experiment (`PaperScenario.paper`: the documented
/// configuration) under law `"modified"` (9) or `"gradient"` (6), with
/// the haptic force on the hand if `feedback`. Returns `(series, table)`:
/// `series` a dict of arrays over the kept ticks (every `every`-th) —
/// `t` (s), `intention`, `leader`, `reference`, `force` `(k, 3)` (m, N),
/// `followers`, `desired`, `error`, `error_rotated` `(k, 2, 3)` (m),
/// `distance_errors` `(k, 3)` (m), `rate_limited`, `fault` `(k,)` — and
/// `table` the run's statistics (m, N, fractions).
#[pyfunction]
#[pyo3(signature = (law = "modified", feedback = true, *, duration = 20.0, first_end = 5.0, every = 1, delta = None, eta = None, amplitude = None, omega = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_paper<'py>(
    py: Python<'py>,
    law: &str,
    feedback: bool,
    duration: f64,
    first_end: f64,
    every: usize,
    delta: Option<f64>,
    eta: Option<f64>,
    amplitude: Option<&Bound<'py, PyAny>>,
    omega: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let kind = match law {
        "modified" => LawKind::Modified,
        "gradient" => LawKind::Gradient,
        other => {
            return Err(arg(
                "law",
                format_args!("must be \"modified\" or \"gradient\", got {other:?}"),
            ));
        }
    };
    if every == 0 {
        return Err(arg("every", "must be at least 1, got 0"));
    }
    let mut sc = PaperScenario::<f64>::paper(kind, feedback);
    sc.duration = duration;
    sc.first_end = first_end;
    sc.config.delta = delta.unwrap_or(sc.config.delta);
    sc.config.eta = eta.unwrap_or(sc.config.eta);
    if let Some(a) = amplitude {
        sc.amplitude = vec3("amplitude", a)?;
    }
    if let Some(w) = omega {
        sc.omega = vec3("omega", w)?;
    }
    let lengths = edge_lengths(&sc)?;
    let mut series = Series::default();
    let mut k = 0usize;
    let summary = py
        .detach(|| {
            sc.run(|s| {
                if k.is_multiple_of(every) {
                    series.push(s);
                }
                k += 1;
            })
        })
        .map_err(sim)?;
    Ok((series.into_dict(py)?, table(py, &summary, &lengths)?))
}

/// The prescribed edge lengths of the scenario's shape (m).
fn edge_lengths(sc: &PaperScenario<f64>) -> PyResult<[f64; 3]> {
    let shape = sc.config.shape().map_err(lib)?;
    let d = shape.distances();
    Ok([d[0], d[1], d[2]])
}
