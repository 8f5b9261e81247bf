//! `amnav._amnav.NativeSession`: the library's stepping session ([`amnav::Session`]) under an
//! agent, for `amnav.gym`. Each call releases the GIL, steps every environment at once and
//! writes what it saw into NumPy arrays the caller allocated once; there is no Python loop over
//! environments anywhere.

use crate::errors::to_py;
use crate::PyWorld;
use amnav::{ObservationsMut, RewardWeights, Session, SessionBackend, NO_ACTION, OBSERVATION_SIZE};
use numpy::{
    PyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadwriteArray1,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Floats per environment in the episode statistics: world, decisions, path length (m),
/// obstacle, target and stall punishments, collisions, retreats. A call writes the rows of
/// the environments whose episode ended in it.
const STATS: usize = 8;

/// Columns of the signals: [`amnav::Signals::NAMES`].
const SIGNALS: usize = amnav::Signals::NAMES.len();

/// N environments stepped by an agent.
#[pyclass(name = "NativeSession", module = "amnav._amnav")]
pub struct PySession {
    session: Option<Session>,
    pool: Option<rayon::ThreadPool>,
    /// The process that made it: its pool's threads live there only.
    process: u32,
    /// Each world's shortest path for each of its robots (m), world after world, NaN where
    /// there is none.
    shortest: Vec<f64>,
    /// The caller's arrays every call writes into, bound once ([`PySession::bind`]).
    bound: Option<BoundArrays>,
    /// The actions of a step and the environments it resets, as the session takes them:
    /// buffers kept between calls.
    actions: Vec<u32>,
    mask: Vec<bool>,
    /// An agent's own wheel speeds, as grid levels: a buffer kept between calls.
    grid: Vec<[u32; 2]>,
}

/// The caller's arrays, by name: the session keeps a reference to each, so they live as long
/// as it does.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct BoundArrays {
    obs: Py<PyArray2<f32>>,
    rewards: Py<PyArray1<f32>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    signals: Py<PyArray2<u8>>,
    stats: Py<PyArray2<f64>>,
    done: Py<PyArray1<bool>>,
    reached: Py<PyArray1<bool>>,
}

/// The bound arrays' memory for one call.
struct Slices<'a> {
    rows: ObservationsMut<'a>,
    stats: &'a mut [f64],
}

fn closed() -> PyErr {
    PyRuntimeError::new_err("the environment is closed")
}

/// A float as Python writes it in a message (`nan`, `inf`, `-inf`, `0.5`).
fn python_float(u: f64) -> String {
    match u {
        u if u.is_nan() => "nan".into(),
        u if u.is_infinite() => if u > 0.0 { "inf" } else { "-inf" }.into(),
        u => format!("{u:?}"),
    }
}

fn shape_error(name: &str, expected: &[usize], got: &[usize]) -> PyErr {
    PyValueError::new_err(format!(
        "{name}: an array of shape {expected:?} was expected, not {got:?}"
    ))
}

/// Refuses an array that is not C-contiguous and writeable, of shape `expected`.
fn check_array<T: numpy::Element, D: numpy::ndarray::Dimension>(
    py: Python<'_>,
    name: &str,
    array: &Py<PyArray<T, D>>,
    expected: &[usize],
) -> PyResult<()> {
    let a = array.bind(py);
    if a.shape() != expected {
        return Err(shape_error(name, expected, a.shape()));
    }
    let writeable: bool = a.getattr("flags")?.getattr("writeable")?.extract()?;
    if !a.is_c_contiguous() || !writeable {
        return Err(PyValueError::new_err(format!(
            "{name}: the array must be C-contiguous and writeable"
        )));
    }
    Ok(())
}

impl BoundArrays {
    fn check(&self, py: Python<'_>, n: usize) -> PyResult<()> {
        check_array(py, "obs", &self.obs, &[n, OBSERVATION_SIZE])?;
        check_array(py, "rewards", &self.rewards, &[n])?;
        check_array(py, "terminated", &self.terminated, &[n])?;
        check_array(py, "truncated", &self.truncated, &[n])?;
        check_array(py, "signals", &self.signals, &[n, SIGNALS])?;
        check_array(py, "stats", &self.stats, &[n, STATS])?;
        check_array(py, "done", &self.done, &[n])?;
        check_array(py, "reached", &self.reached, &[n])
    }

    /// The arrays' memory.
    ///
    /// # Safety
    ///
    /// The arrays were checked C-contiguous, writeable and of the session's shapes when they
    /// were bound, and the session holds them; the caller writes them only while it holds the
    /// GIL or, with the GIL released, alone: `NativeSession`'s calls take it mutably (PyO3
    /// refuses a second at once), and `amnav.gym` lends its arrays to no one while it steps.
    unsafe fn slices<'a>(&'a self, py: Python<'a>) -> PyResult<Slices<'a>> {
        Ok(Slices {
            rows: ObservationsMut {
                values: slice_of(self.obs.bind(py).as_slice_mut())?,
                rewards: slice_of(self.rewards.bind(py).as_slice_mut())?,
                terminated: slice_of(self.terminated.bind(py).as_slice_mut())?,
                truncated: slice_of(self.truncated.bind(py).as_slice_mut())?,
                signals: bytemuck::cast_slice_mut(slice_of(self.signals.bind(py).as_slice_mut())?),
                done: slice_of(self.done.bind(py).as_slice_mut())?,
                reached: slice_of(self.reached.bind(py).as_slice_mut())?,
            },
            stats: slice_of(self.stats.bind(py).as_slice_mut())?,
        })
    }
}

/// What a call does with the session, writing into the bound rows.
enum Work<'a> {
    Reset {
        mask: Option<&'a [bool]>,
        seeds: Option<Vec<u32>>,
    },
    Step {
        actions: &'a [u32],
        reset: Option<&'a [bool]>,
    },
    Wheels {
        grid: &'a [[u32; 2]],
        denominator: u32,
        reset: Option<&'a [bool]>,
    },
}

impl PySession {
    fn session(&mut self) -> PyResult<&mut Session> {
        if self.process != std::process::id() {
            return Err(PyRuntimeError::new_err(
                "the environment was made in another process, which this one was forked from: make the environments in the process that steps them",
            ));
        }
        self.session.as_mut().ok_or_else(closed)
    }

    /// Runs `work` on the session with the GIL released (in the session's pool, when it has
    /// one), writing straight into the bound arrays, and the statistics of the episodes that
    /// ended. Nothing is allocated.
    fn call(&mut self, py: Python<'_>, work: Work<'_>) -> PyResult<()> {
        self.session()?;
        let bound = self.bound.as_ref().ok_or_else(|| {
            PyRuntimeError::new_err("the session's arrays are not bound: call bind(out) first")
        })?;
        // SAFETY: see `BoundArrays::slices`.
        let Slices { mut rows, stats } = unsafe { bound.slices(py)? };
        let pool = self.pool.as_ref();
        let session = self.session.as_mut().ok_or_else(closed)?;
        py.detach(move || -> amnav::Result<()> {
            let run = || match work {
                Work::Reset { mask, seeds } => {
                    session.reset_into(mask, seeds.as_deref(), &mut rows)
                }
                Work::Step { actions, reset } => session.step_into(actions, reset, &mut rows),
                Work::Wheels {
                    grid,
                    denominator,
                    reset,
                } => session.step_wheels_into(grid, denominator, reset, &mut rows),
            };
            match pool {
                Some(pool) => pool.install(run)?,
                None => run()?,
            }
            // The statistics of the episodes that ended: the only rows anyone reads.
            for i in 0..session.len() {
                if !(rows.terminated[i] || rows.truncated[i]) {
                    continue;
                }
                let (decisions, c) = session.counts_seen(i);
                stats[i * STATS..(i + 1) * STATS].copy_from_slice(&[
                    session.episode_world(i) as f64,
                    decisions as f64,
                    c.path_length() as f64 / 65536.0,
                    c.obstacle_punishments as f64,
                    c.target_punishments as f64,
                    c.stall_punishments as f64,
                    c.collisions as f64,
                    c.retreats as f64,
                ]);
            }
            Ok(())
        })
        .map_err(to_py)
    }

    /// Reads each environment's pair of `pairs` (shape (n, 2)) into the session's grid by
    /// `level` (environment, pair), which refuses a pair with the error to raise; and
    /// `reset`'s mask.
    fn read_pairs<T: numpy::Element + Copy>(
        &mut self,
        pairs: &numpy::PyReadonlyArray2<'_, T>,
        reset: Option<&PyReadonlyArray1<'_, bool>>,
        level: impl Fn(usize, [T; 2]) -> PyResult<[u32; 2]>,
    ) -> PyResult<()> {
        let n = self.session()?.len();
        let g = pairs.as_array();
        if g.shape() != [n, 2] {
            return Err(shape_error("actions", &[n, 2], g.shape()));
        }
        if let Some(m) = reset {
            self.read_mask("reset", m)?;
        }
        match g.as_slice() {
            // The usual case, the caller's own contiguous array, read flat.
            Some(flat) => {
                for (i, (pair, slot)) in flat.chunks_exact(2).zip(&mut self.grid).enumerate() {
                    *slot = level(i, [pair[0], pair[1]])?;
                }
            }
            None => {
                for (i, (row, slot)) in g.outer_iter().zip(&mut self.grid).enumerate() {
                    *slot = level(i, [row[0], row[1]])?;
                }
            }
        }
        Ok(())
    }

    /// Steps by what the call read into the session's buffers: the actions, or with `wheels`
    /// (its denominator) the grid [`PySession::read_pairs`] read; with `resetting`, the mask it
    /// read begins those environments' next episodes.
    fn step_read(&mut self, py: Python<'_>, wheels: Option<u32>, resetting: bool) -> PyResult<()> {
        let (actions, grid, mask) = (
            std::mem::take(&mut self.actions),
            std::mem::take(&mut self.grid),
            std::mem::take(&mut self.mask),
        );
        let reset = resetting.then_some(&mask[..]);
        let work = match wheels {
            None => Work::Step {
                actions: &actions,
                reset,
            },
            Some(denominator) => Work::Wheels {
                grid: &grid,
                denominator,
                reset,
            },
        };
        let done = self.call(py, work);
        (self.actions, self.grid, self.mask) = (actions, grid, mask);
        done
    }

    /// Reads `mask` into the session's mask buffer, refused unless it is `n` long.
    fn read_mask(&mut self, name: &str, mask: &PyReadonlyArray1<'_, bool>) -> PyResult<()> {
        let m = mask.as_array();
        let n = self.actions.len();
        if m.len() != n {
            return Err(shape_error(name, &[n], &[m.len()]));
        }
        for (slot, &v) in self.mask.iter_mut().zip(m.iter()) {
            *slot = v;
        }
        Ok(())
    }
}

fn slice_of<T>(r: Result<&mut [T], numpy::AsSliceError>) -> PyResult<&mut [T]> {
    r.map_err(not_contiguous)
}

fn not_contiguous(_: numpy::AsSliceError) -> PyErr {
    PyValueError::new_err("the output arrays must be C-contiguous")
}

#[pymethods]
impl PySession {
    /// `worlds`' environments, seeded `seeds`, as `run`'s options `options` (keyword to value:
    /// the preset, settings, robots and backend) ask; `retreat` offers the retreat, `weights`
    /// are the rewards' weights.
    #[new]
    #[pyo3(signature = (worlds, seeds, options, retreat, weights))]
    fn new(
        py: Python<'_>,
        worlds: Vec<PyWorld>,
        seeds: Vec<u32>,
        options: &Bound<'_, PyDict>,
        retreat: bool,
        weights: (f32, f32, f32, f32, f32),
    ) -> PyResult<PySession> {
        let given = crate::options::given(&amnav::options::RUN, options)?;
        let (_, mut params, robots) = amnav::model_options(&given).map_err(to_py)?;
        let worlds: Vec<amnav::World> = worlds.into_iter().map(|w| w.world).collect();
        let spec = amnav::engine_spec(&given).map_err(to_py)?;
        let threads = spec.threads;
        let backend = match crate::chosen(&spec)? {
            amnav::Chosen::Gpu(gpu) => SessionBackend::Gpu(gpu.into()),
            amnav::Chosen::Cpu(_) => SessionBackend::Cpu,
        };
        // The shared pool, unless the call asks for its threads or this process was forked
        // from one whose shared pool is gone with the fork.
        let pool = match threads {
            Some(_) => Some(crate::watch::pool(threads)?),
            None if amnav::forked() => Some(crate::watch::pool(None)?),
            None => None,
        };
        let (r, p) = (params.radius, params.target_radius);
        let make = || -> amnav::Result<(Session, Vec<f64>)> {
            let worlds = robots.apply(worlds, &mut params)?;
            let shortest = {
                use rayon::prelude::*;
                let ways: Vec<amnav::World> = worlds
                    .iter()
                    .flat_map(|w| (0..w.robot_count()).map(|k| w.as_robot(k)))
                    .collect();
                ways.par_iter()
                    .map(|w| w.shortest_path(r, p).unwrap_or(f64::NAN))
                    .collect()
            };
            let mut session = Session::agent(worlds, &params, &seeds, retreat, backend)?;
            let (reached, reward, obstacle, target, stall) = weights;
            session.set_weights(RewardWeights {
                reached,
                reward,
                obstacle,
                target,
                stall,
            });
            Ok((session, shortest))
        };
        let (session, shortest) = py
            .detach(|| match &pool {
                Some(pool) => pool.install(make),
                None => make(),
            })
            .map_err(to_py)?;
        let n = session.len();
        Ok(PySession {
            session: Some(session),
            pool,
            process: std::process::id(),
            shortest,
            bound: None,
            actions: vec![NO_ACTION; n],
            mask: vec![false; n],
            grid: vec![[0; 2]; n],
        })
    }

    /// Binds the arrays every later call writes into, a dict of them by name (`obs`,
    /// `rewards`, `terminated`, `truncated`, `signals`, `stats`, `done`, `reached`): each
    /// C-contiguous, writeable and of the session's shape. The session keeps them.
    fn bind(&mut self, py: Python<'_>, out: BoundArrays) -> PyResult<()> {
        let n = self.session()?.len();
        out.check(py, n)?;
        self.bound = Some(out);
        Ok(())
    }

    /// Starts new episodes where `mask` is set (everywhere without one), reseeding them from
    /// `seeds` when given; writes the first observations into the bound arrays.
    #[pyo3(signature = (mask, seeds))]
    fn reset(
        &mut self,
        py: Python<'_>,
        mask: Option<PyReadonlyArray1<'_, bool>>,
        seeds: Option<Vec<u32>>,
    ) -> PyResult<()> {
        if let Some(m) = &mask {
            self.read_mask("reset_mask", m)?;
        }
        let given = std::mem::take(&mut self.mask);
        let done = self.call(
            py,
            Work::Reset {
                mask: mask.is_some().then_some(&given[..]),
                seeds,
            },
        );
        self.mask = given;
        done
    }

    /// Applies `actions` (int64, one per environment, 0..4), except that the environments
    /// `reset` selects begin their next episode instead (their action is ignored); writes what
    /// happened into the bound arrays.
    #[pyo3(signature = (actions, reset))]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray1<'_, i64>,
        reset: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        let n = self.session()?.len();
        let a = actions.as_array();
        if a.len() != n {
            return Err(shape_error("actions", &[n], &[a.len()]));
        }
        if let Some(m) = &reset {
            self.read_mask("reset", m)?;
        }
        let resetting = reset.is_some();
        for (i, (&v, slot)) in a.iter().zip(self.actions.iter_mut()).enumerate() {
            if resetting && self.mask[i] {
                *slot = NO_ACTION;
            } else if (0..amnav::ACTIONS as i64).contains(&v) {
                *slot = v as u32;
            } else {
                return Err(PyValueError::new_err(format!(
                    "actions[{i}] is {v}, not one of the actions 0, 1, 2, 3"
                )));
            }
        }
        self.step_read(py, None, resetting)
    }

    /// Applies each environment's own wheel speeds, `grid[i] / denominator` of the wheel
    /// speed range (int64, shape (n, 2): left and right, each 0..=denominator), except that the
    /// environments `reset` selects begin their next episode instead; writes what happened
    /// into the bound arrays.
    #[pyo3(signature = (grid, denominator, reset))]
    fn step_wheels(
        &mut self,
        py: Python<'_>,
        grid: numpy::PyReadonlyArray2<'_, i64>,
        denominator: u32,
        reset: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        self.read_pairs(&grid, reset.as_ref(), |i, [l, r]| {
            let level = |v: i64| u32::try_from(v).ok().filter(|&v| v <= denominator);
            match (level(l), level(r)) {
                (Some(l), Some(r)) => Ok([l, r]),
                _ => Err(PyValueError::new_err(format!(
                    "actions[{i}] is [{l}, {r}], not two levels from 0 to {denominator}"
                ))),
            }
        })?;
        self.step_read(py, Some(denominator), reset.is_some())
    }

    /// [`PySession::step_wheels`] of each environment's wheel speeds as the Box of
    /// `amnav.gym`'s `"wheels"` actions gives them (float32 or float64, shape (n, 2), -1 the
    /// slower end of the range and 1 the faster): clipped to [-1, 1], then snapped to the
    /// nearest of `denominator` steps, a half to the even one (as NumPy's `rint`).
    #[pyo3(signature = (speeds, denominator, reset))]
    fn step_speeds(
        &mut self,
        py: Python<'_>,
        speeds: &Bound<'_, PyAny>,
        denominator: u32,
        reset: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        let half = denominator as f64 / 2.0;
        let snap = |i: usize, pair: [f64; 2]| {
            if !pair.iter().all(|u| u.is_finite()) {
                let [l, r] = pair.map(python_float);
                return Err(PyValueError::new_err(format!(
                    "actions[{i}] is [{l}, {r}], not two finite wheel speeds"
                )));
            }
            Ok(pair.map(|u| ((u.clamp(-1.0, 1.0) + 1.0) * half).round_ties_even() as u32))
        };
        if let Ok(single) = speeds.extract::<numpy::PyReadonlyArray2<'_, f32>>() {
            self.read_pairs(&single, reset.as_ref(), |i, p| snap(i, p.map(f64::from)))?;
        } else if let Ok(double) = speeds.extract::<numpy::PyReadonlyArray2<'_, f64>>() {
            self.read_pairs(&double, reset.as_ref(), snap)?;
        } else {
            return Err(PyValueError::new_err(
                "actions: a float32 or float64 array of wheel speeds, shape (n, 2), was expected",
            ));
        }
        self.step_read(py, Some(denominator), reset.is_some())
    }

    /// The number of environments.
    #[getter]
    fn num_envs(&self) -> PyResult<usize> {
        Ok(self.session.as_ref().ok_or_else(closed)?.len())
    }

    /// The robots of each world: environments `g R .. (g + 1) R` are one world's robots.
    #[getter]
    fn robots(&self) -> PyResult<usize> {
        Ok(self.session.as_ref().ok_or_else(closed)?.robots())
    }

    /// Each world's shortest path (m) for each of its robots, world after world (world w's
    /// robot k at `w R + k`): SPL's `l`, NaN where there is none.
    #[getter]
    fn shortest_paths(&self) -> Vec<f64> {
        self.shortest.clone()
    }

    /// `cpu` or `gpu`.
    #[getter]
    fn backend(&self) -> PyResult<&'static str> {
        Ok(self.session.as_ref().ok_or_else(closed)?.backend())
    }

    /// Decisions made so far.
    #[getter]
    fn decisions(&self) -> PyResult<u64> {
        Ok(self.session.as_ref().ok_or_else(closed)?.decisions())
    }

    /// The largest arena's diagonal and the sensor range (m), for the observation space.
    #[getter]
    fn bounds(&self) -> PyResult<(f64, f64, f64, f64)> {
        let s = self.session.as_ref().ok_or_else(closed)?;
        let diagonal = s
            .worlds()
            .iter()
            .map(|w| w.width.hypot(w.height))
            .fold(0.0, f64::max);
        let p = s.params();
        Ok((diagonal, p.sensor_range, p.v_high, p.v_low))
    }

    /// Environment `env`'s pose: x, y (m) and heading (degrees).
    fn pose(&mut self, env: usize) -> PyResult<(f64, f64, f64)> {
        let s = self.session()?;
        if env >= s.len() {
            return Err(PyValueError::new_err(format!(
                "env: {env} is not one of the {} environments",
                s.len()
            )));
        }
        s.pose(env).map_err(to_py)
    }

    /// Environment `env` drawn as the trajectory animation draws a frame, `size` pixels on the
    /// long side: its world, `path` (its positions so far), its sonar cones as `readings` (m)
    /// say, its disc and a caption. An RGB array of shape (height, width, 3).
    #[pyo3(signature = (env, readings, path, caption, size))]
    fn frame<'py>(
        &mut self,
        py: Python<'py>,
        env: usize,
        readings: [f64; 3],
        path: Vec<(f64, f64)>,
        caption: String,
        size: u32,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        let pose = self.pose(env)?;
        let s = self.session()?;
        let world = s.episode_world(env) as usize;
        // The other robots of its world, each in its colour, but those that have left it.
        let robots = s.robots();
        let first = env - env % robots;
        let mut mates = Vec::new();
        for k in (0..robots).filter(|&k| first + k != env) {
            if s.has_left(first + k).map_err(to_py)? {
                continue;
            }
            let (x, y, _) = s.pose(first + k).map_err(to_py)?;
            mates.push((k, (x, y)));
        }
        let view = amnav_render::animate::AgentView {
            pose,
            readings,
            path: &path,
            robot: env % robots,
            mates: &mates,
            caption,
        };
        let (world, params) = (&s.worlds()[world], s.params());
        let (rgb, w, h) = py
            .detach(|| amnav_render::animate::agent_frame(world, params, &view, size))
            .map_err(to_py)?;
        let array = numpy::ndarray::Array3::from_shape_vec((h as usize, w as usize, 3), rgb)
            .map_err(|e| PyRuntimeError::new_err(format!("the frame: {e}")))?;
        Ok(numpy::IntoPyArray::into_pyarray(array, py))
    }

    /// Writes into `out` (int64, one per environment) the world each environment's episode
    /// runs in, an index into the session's worlds.
    fn episode_worlds(&mut self, mut out: PyReadwriteArray1<'_, i64>) -> PyResult<()> {
        let s = self.session()?;
        let out = out.as_slice_mut().map_err(not_contiguous)?;
        if out.len() != s.len() {
            return Err(shape_error("out", &[s.len()], &[out.len()]));
        }
        for (i, o) in out.iter_mut().enumerate() {
            *o = s.episode_world(i) as i64;
        }
        Ok(())
    }

    /// Frees the session (its GPU buffers too); every later call raises.
    fn close(&mut self) {
        self.session = None;
    }
}
