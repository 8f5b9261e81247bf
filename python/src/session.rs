//! `amnav._amnav.NativeSession`: the library's stepping session ([`amnav::Session`]) under an
//! agent, for `amnav.gym`. Each call releases the GIL, steps every environment at once and
//! writes what it saw into NumPy arrays the caller allocated once; there is no Python loop over
//! environments anywhere.

use crate::errors::to_py;
use crate::PyWorld;
use amnav::{RewardWeights, Session, SessionBackend, NO_ACTION, OBSERVATION_SIZE};
use numpy::{PyReadonlyArray1, PyReadwriteArray1, PyReadwriteArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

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
}

/// The arrays one call writes into, a dict of them by name.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct Outputs<'py> {
    obs: PyReadwriteArray2<'py, f32>,
    rewards: PyReadwriteArray1<'py, f32>,
    terminated: PyReadwriteArray1<'py, bool>,
    truncated: PyReadwriteArray1<'py, bool>,
    signals: PyReadwriteArray2<'py, u8>,
    stats: PyReadwriteArray2<'py, f64>,
    done: PyReadwriteArray1<'py, bool>,
    reached: PyReadwriteArray1<'py, bool>,
}

fn closed() -> PyErr {
    PyRuntimeError::new_err("the environment is closed")
}

fn shape_error(name: &str, expected: &[usize], got: &[usize]) -> PyErr {
    PyValueError::new_err(format!(
        "{name}: an array of shape {expected:?} was expected, not {got:?}"
    ))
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
    /// one), then copies the session's buffers into `out`.
    fn call(
        &mut self,
        py: Python<'_>,
        out: &mut Outputs<'_>,
        work: impl FnOnce(&mut Session) -> amnav::Result<()> + Send,
    ) -> PyResult<()> {
        let n = self.session()?.len();
        check_outputs(out, n)?;
        let pool = self.pool.as_ref();
        let session = self.session.as_mut().ok_or_else(closed)?;
        let obs = out.obs.as_slice_mut().map_err(not_contiguous)?;
        let rewards = out.rewards.as_slice_mut().map_err(not_contiguous)?;
        let terminated = out.terminated.as_slice_mut().map_err(not_contiguous)?;
        let truncated = out.truncated.as_slice_mut().map_err(not_contiguous)?;
        let signals = out.signals.as_slice_mut().map_err(not_contiguous)?;
        let stats = out.stats.as_slice_mut().map_err(not_contiguous)?;
        let done = out.done.as_slice_mut().map_err(not_contiguous)?;
        let reached = out.reached.as_slice_mut().map_err(not_contiguous)?;
        py.detach(move || -> amnav::Result<()> {
            match pool {
                Some(pool) => pool.install(|| work(session))?,
                None => work(session)?,
            }
            let o = session.observations();
            obs.copy_from_slice(&o.values);
            rewards.copy_from_slice(&o.rewards);
            terminated.copy_from_slice(&o.terminated);
            truncated.copy_from_slice(&o.truncated);
            done.copy_from_slice(&o.done);
            reached.copy_from_slice(&o.reached);
            let mut ended = Vec::new();
            for (i, s) in o.signals.iter().enumerate() {
                signals[i * SIGNALS..(i + 1) * SIGNALS].copy_from_slice(&s.as_array());
                if o.terminated[i] || o.truncated[i] {
                    ended.push(i);
                }
            }
            // The statistics of the episodes that ended: the only rows anyone reads.
            for i in ended {
                let e = session.episode(i)?;
                let c = e.counts;
                stats[i * STATS..(i + 1) * STATS].copy_from_slice(&[
                    e.world as f64,
                    e.decisions as f64,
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
}

fn not_contiguous(_: numpy::AsSliceError) -> PyErr {
    PyValueError::new_err("the output arrays must be C-contiguous")
}

fn check_outputs(out: &Outputs<'_>, n: usize) -> PyResult<()> {
    let checks: [(&str, Vec<usize>, &[usize]); 8] = [
        ("obs", vec![n, OBSERVATION_SIZE], out.obs.shape()),
        ("rewards", vec![n], out.rewards.shape()),
        ("terminated", vec![n], out.terminated.shape()),
        ("truncated", vec![n], out.truncated.shape()),
        ("signals", vec![n, SIGNALS], out.signals.shape()),
        ("stats", vec![n, STATS], out.stats.shape()),
        ("done", vec![n], out.done.shape()),
        ("reached", vec![n], out.reached.shape()),
    ];
    for (name, expected, got) in checks {
        if expected != got {
            return Err(shape_error(name, &expected, got));
        }
    }
    Ok(())
}

#[pymethods]
impl PySession {
    #[new]
    #[pyo3(signature = (worlds, preset, sets, seeds, retreat, backend, gpu_api, weights, threads, robots=(None, "stay", false)))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        worlds: Vec<PyWorld>,
        preset: &str,
        sets: Vec<String>,
        seeds: Vec<u32>,
        retreat: bool,
        backend: &str,
        gpu_api: &str,
        weights: (f32, f32, f32, f32, f32),
        threads: Option<usize>,
        robots: (Option<u32>, &str, bool),
    ) -> PyResult<PySession> {
        let (_, mut params) = crate::params(preset, None, &sets)?;
        let worlds: Vec<amnav::World> = worlds.into_iter().map(|w| w.world).collect();
        let robots = crate::robot_choice(robots)?;
        let api = crate::gpu_api(gpu_api)?;
        let backend = match crate::backend_choice(backend)? {
            amnav::BackendChoice::Cpu => SessionBackend::Cpu,
            choice => match crate::gpu(api)? {
                Some(gpu) if choice == amnav::BackendChoice::Gpu || !gpu.is_software() => {
                    SessionBackend::Gpu(gpu.into())
                }
                None if choice == amnav::BackendChoice::Gpu => return Err(crate::no_gpu(api)),
                _ => SessionBackend::Cpu,
            },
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
        Ok(PySession {
            session: Some(session),
            pool,
            process: std::process::id(),
            shortest,
        })
    }

    /// Starts new episodes where `mask` is set (everywhere without one), reseeding them from
    /// `seeds` when given; writes the first observations into `out`.
    #[pyo3(signature = (mask, seeds, out))]
    fn reset(
        &mut self,
        py: Python<'_>,
        mask: Option<PyReadonlyArray1<'_, bool>>,
        seeds: Option<Vec<u32>>,
        mut out: Outputs<'_>,
    ) -> PyResult<()> {
        let mask: Option<Vec<bool>> = mask.map(|m| m.as_array().to_vec());
        self.call(py, &mut out, move |s| {
            s.reset(mask.as_deref(), seeds.as_deref()).map(|_| ())
        })
    }

    /// Applies `actions` (int64, one per environment, 0..4), except that the environments
    /// `reset` selects begin their next episode instead (their action is ignored); writes what
    /// happened into `out`.
    #[pyo3(signature = (actions, reset, out))]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray1<'_, i64>,
        reset: Option<PyReadonlyArray1<'_, bool>>,
        mut out: Outputs<'_>,
    ) -> PyResult<()> {
        let n = self.session()?.len();
        let a = actions.as_array();
        if a.len() != n {
            return Err(shape_error("actions", &[n], &[a.len()]));
        }
        let reset = reset.map(|m| m.as_array().to_vec());
        if let Some(m) = &reset {
            if m.len() != n {
                return Err(shape_error("reset", &[n], &[m.len()]));
            }
        }
        let mut words = Vec::with_capacity(n);
        for (i, &v) in a.iter().enumerate() {
            let ignored = reset.as_ref().is_some_and(|m| m[i]);
            if ignored || (0..amnav::ACTIONS as i64).contains(&v) {
                words.push(if ignored { NO_ACTION } else { v as u32 });
            } else {
                return Err(PyValueError::new_err(format!(
                    "actions[{i}] is {v}, not one of the actions 0, 1, 2, 3"
                )));
            }
        }
        self.call(py, &mut out, move |s| match &reset {
            Some(mask) => s.step_resetting(&words, mask).map(|_| ()),
            None => s.step(&words).map(|_| ()),
        })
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
        let world = s.episode(env).map_err(to_py)?.world as usize;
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
        let view = amnav::AgentView {
            pose,
            readings,
            path: &path,
            robot: env % robots,
            mates: &mates,
            caption,
        };
        let (world, params) = (&s.worlds()[world], s.params());
        let (rgb, w, h) = py
            .detach(|| amnav::agent_frame(world, params, &view, size))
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
