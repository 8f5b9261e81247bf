//! `amnav._amnav`: the native half of the Python package. It is thin on purpose: every
//! validation, run and file is the library's (`amnav::RunRequest`, `amnav::run_sweep`,
//! `amnav::CheckRequest`), so a batch from Python and one from `amnav run` are the same bytes.
//! Records cross as NumPy arrays that own the Rust vectors they were built in (no copy); the
//! friendly surface (keyword arguments, pandas, tqdm) is `amnav/__init__.py`.

mod columns;
mod errors;
mod options;
mod session;
mod watch;

use amnav::{BackendChoice, Engine, Family, FinishedRun, Gpu, GpuApi, RunRequest, World};
use columns::Dtype;
use errors::to_py;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// A world: an arena, a start, a target and obstacles.
#[pyclass(name = "World", module = "amnav", frozen, from_py_object)]
#[derive(Clone)]
struct PyWorld {
    world: World,
    /// The family text it was drawn from, when it was.
    family: Option<Arc<String>>,
}

#[pymethods]
impl PyWorld {
    /// Reads and validates a world file, or gives a shipped world by name (`dense12`) when no
    /// such file exists; a shipped family's name is refused (it needs its worlds' range), and
    /// an unknown name is refused with the names there are, as the command line does.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyWorld> {
        if !amnav::is_input(&path) {
            return match amnav::resolve(&path).map_err(to_py)? {
                amnav::Input::World(world) => Ok(PyWorld {
                    world,
                    family: None,
                }),
                amnav::Input::Family(_) => Err(to_py(amnav::Error::Option {
                    name: "worlds".into(),
                    reason: format!(
                        "{} is a family: say which of its worlds, as ⟨worlds A..B⟩",
                        path.display()
                    ),
                })),
            };
        }
        Ok(PyWorld {
            world: watch::watched(py, 0, None, |_, stop| World::load_until(&path, &stop))?,
            family: None,
        })
    }

    /// Validates a world given as TOML text; `name` is used when the text sets none.
    #[staticmethod]
    #[pyo3(signature = (text, name = "world"))]
    fn from_toml(text: &str, name: &str) -> PyResult<PyWorld> {
        Ok(PyWorld {
            world: World::parse(text, "<text>", name).map_err(to_py)?,
            family: None,
        })
    }

    /// One of the shipped worlds by name.
    #[staticmethod]
    fn shipped(name: &str) -> PyResult<PyWorld> {
        let names: Vec<&str> = amnav::EMBEDDED_WORLDS.iter().map(|(n, _)| *n).collect();
        match World::shipped(name) {
            Some(world) => Ok(PyWorld {
                world,
                family: None,
            }),
            None => Err(PyValueError::new_err(format!(
                "no shipped world is called `{name}` (the shipped worlds: {})",
                names.join(", ")
            ))),
        }
    }

    /// A pickled world, as `__reduce__` gives it: its text parsed again under its name and
    /// source, at its index in its family (the same world, field for field).
    #[staticmethod]
    #[pyo3(signature = (text, source, name, index, family))]
    fn _restore(
        text: &str,
        source: &str,
        name: &str,
        index: u32,
        family: Option<String>,
    ) -> PyResult<PyWorld> {
        let mut world = World::parse(text, source, name).map_err(to_py)?;
        world.index = index;
        Ok(PyWorld {
            world,
            family: family.map(Arc::new),
        })
    }

    /// Pickling (for a process pool, or an executor's workers): the world's text, name, source
    /// and index, which [`PyWorld::_restore`] makes the same world of again.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (String, String, String, u32, Option<String>),
    )> {
        let restore = py.get_type::<PyWorld>().getattr("_restore")?;
        let w = &self.world;
        Ok((
            restore,
            (
                w.text.clone(),
                w.source.clone(),
                w.name.clone(),
                w.index,
                self.family.as_ref().map(|f| f.to_string()),
            ),
        ))
    }

    /// The names of the shipped worlds.
    #[staticmethod]
    fn shipped_names() -> Vec<&'static str> {
        amnav::EMBEDDED_WORLDS.iter().map(|(n, _)| *n).collect()
    }

    #[getter]
    fn name(&self) -> &str {
        &self.world.name
    }

    /// The file it came from, the shipped name, or `FAMILY#INDEX`.
    #[getter]
    fn source(&self) -> &str {
        &self.world.source
    }

    /// Its index in its family (0 for a world file, a family of one).
    #[getter]
    fn index(&self) -> u32 {
        self.world.index
    }

    #[getter]
    fn obstacles(&self) -> usize {
        self.world.shapes.len()
    }

    /// The arena's width and height, in metres.
    #[getter]
    fn size(&self) -> (f64, f64) {
        (self.world.width, self.world.height)
    }

    /// The start: x, y (m) and heading (degrees).
    #[getter]
    fn start(&self) -> (f64, f64, f64) {
        self.world.start
    }

    /// The robots the world holds: 1 and those its `[[robots]]` tables add.
    #[getter]
    fn robots(&self) -> usize {
        self.world.robot_count()
    }

    /// The target: x, y (m).
    #[getter]
    fn target(&self) -> (f64, f64) {
        self.world.target
    }

    /// The world's TOML text.
    #[getter]
    fn text(&self) -> &str {
        &self.world.text
    }

    /// The shortest collision-free path from the start to the target for a robot of `radius`
    /// metres, or None when there is none.
    #[pyo3(signature = (radius = 0.15))]
    fn shortest_path(&self, radius: f64) -> Option<f64> {
        self.world.shortest_path(radius, 0.15)
    }

    /// One line: the name, the arena, the obstacles.
    fn summary(&self) -> String {
        self.world.summary()
    }

    fn __repr__(&self) -> String {
        format!("<amnav.World {}>", self.world.summary())
    }
}

/// A family file: a generator of worlds, each a pure function of its index.
#[pyclass(name = "Family", module = "amnav", frozen)]
struct PyFamily {
    family: Family,
    text: Arc<String>,
}

#[pymethods]
impl PyFamily {
    /// Reads and validates a family file, or gives a shipped family by name (`forest`) when
    /// no such file exists.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyFamily> {
        if !amnav::is_input(&path) {
            let family = match amnav::resolve_as(&path, true).map_err(to_py)? {
                amnav::Input::Family(family) => family,
                amnav::Input::World(_) => {
                    return Err(PyValueError::new_err(format!(
                        "{}: a shipped world, not a family (the families: {})",
                        path.display(),
                        amnav::EMBEDDED_FAMILIES
                            .iter()
                            .map(|(n, _)| *n)
                            .collect::<Vec<_>>()
                            .join(", ")
                    )))
                }
            };
            return Ok(PyFamily {
                text: Arc::new(family.text.clone()),
                family,
            });
        }
        let family = watch::watched(py, 0, None, |_, stop| Family::load_until(&path, &stop))?;
        Ok(PyFamily {
            text: Arc::new(family.text.clone()),
            family,
        })
    }

    /// Validates a family given as TOML text.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<PyFamily> {
        let family = Family::parse(text, "<text>").map_err(to_py)?;
        Ok(PyFamily {
            text: Arc::new(family.text.clone()),
            family,
        })
    }

    #[getter]
    fn name(&self) -> &str {
        &self.family.name
    }

    /// The family with `robots` robots in each world, unless its file sets `robots`.
    fn with_robots(&self, robots: u32) -> PyResult<PyFamily> {
        Ok(PyFamily {
            family: self.family.clone().with_robots(robots).map_err(to_py)?,
            text: self.text.clone(),
        })
    }

    /// The robots each world of the family holds.
    #[getter]
    fn robots(&self) -> u32 {
        self.family.robots
    }

    /// World `index` of the family.
    fn world(&self, py: Python<'_>, index: u32) -> PyResult<PyWorld> {
        let family = &self.family;
        let generated = py.detach(|| family.world(index)).map_err(to_py)?;
        Ok(PyWorld {
            world: generated.world,
            family: Some(self.text.clone()),
        })
    }

    /// Worlds `start` to `stop - 1` of the family, drawn in parallel.
    fn worlds(&self, py: Python<'_>, start: i64, stop: i64) -> PyResult<Vec<PyWorld>> {
        if stop <= start {
            return Err(PyValueError::new_err(format!(
                "worlds {start}..{stop} is empty: stop must be above start"
            )));
        }
        let index = |i: i64| {
            u32::try_from(i).map_err(|_| {
                PyValueError::new_err(format!(
                    "worlds {start}..{stop}: {i} is outside the world indices 0 to {}",
                    u32::MAX
                ))
            })
        };
        let (start, stop) = (index(start)?, index(stop)?);
        let family = &self.family;
        let generated = watch::watched(py, (stop - start) as u64, None, |reporter, flag| {
            family.worlds_until(start..stop, &|| reporter.advance(1, 0), &flag)
        })?;
        Ok(generated
            .into_iter()
            .map(|g| PyWorld {
                world: g.world,
                family: Some(self.text.clone()),
            })
            .collect())
    }

    fn __repr__(&self) -> String {
        format!("<amnav.Family {}>", self.family.name)
    }
}

/// The graphics API a `gpu_api` names, as `--gpu-api` takes it.
/// The GPU of each API, opened once per process: building the shaders takes seconds on a
/// software adapter.
fn gpu(api: GpuApi) -> amnav::Result<Option<Arc<Gpu>>> {
    static GPUS: Mutex<Vec<(GpuApi, Option<Arc<Gpu>>)>> = Mutex::new(Vec::new());
    let mut opened = GPUS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, gpu)) = opened.iter().find(|(a, _)| *a == api) {
        return Ok(gpu.clone());
    }
    let gpu = Gpu::open_api(api)?.map(Arc::new);
    opened.push((api, gpu.clone()));
    Ok(gpu)
}

/// The backend `spec` names, as every command opens one (`EngineSpec::choose`), its GPU the
/// one this process keeps for the API: `auto` takes a hardware adapter and otherwise the CPU
/// path, quietly.
pub fn chosen(spec: &amnav::EngineSpec) -> PyResult<amnav::Chosen<Arc<Gpu>>> {
    // The adapter's name for a software one.
    let software = |gpu: &Arc<Gpu>| gpu.is_software().then(|| gpu.info.name.clone());
    spec.choose(gpu, software).map_err(to_py)
}

/// The engine `spec` names (see [`chosen`]).
fn engine(spec: &amnav::EngineSpec) -> PyResult<Arc<dyn Engine>> {
    Ok(match chosen(spec)? {
        amnav::Chosen::Gpu(gpu) => gpu,
        amnav::Chosen::Cpu(_) => Arc::new(amnav::Cpu),
    })
}

/// A finished run, as the package's `Run` holds it.
#[pyclass(name = "NativeRun", module = "amnav._amnav", frozen)]
struct PyRun {
    run: FinishedRun,
}

/// Some columns of the output schema, with their NumPy dtypes.
fn dtypes(columns: &[amnav::schema::Column]) -> Vec<(&'static str, Dtype)> {
    use amnav::schema::ColumnType;
    columns
        .iter()
        .map(|&(name, kind)| {
            let dtype = match kind {
                ColumnType::Int => Dtype::Int,
                ColumnType::UInt => Dtype::UInt,
                ColumnType::Float => Dtype::Float,
                ColumnType::Text => Dtype::Str,
            };
            (name, dtype)
        })
        .collect()
}

#[pymethods]
impl PyRun {
    /// trials.csv as a dict of NumPy arrays, one per column, each owning its Rust buffer.
    fn records<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let run = &self.run;
        let columns = py.detach(|| columns::trials(&run.batch, &run.outcome));
        columns::to_dict(py, columns)
    }

    /// The traced instances' trajectories: {instance: dict of NumPy arrays}.
    fn traces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let run = &self.run;
        let dict = PyDict::new(py);
        let mut traced: Vec<&usize> = run.outcome.traces.keys().collect();
        traced.sort();
        for &i in traced {
            let csv = amnav::trace_csv(&run.batch.params[0], &run.outcome.traces[&i]);
            let file = amnav::schema::trace_file(i);
            let dtypes = dtypes(&amnav::schema::TRACE);
            let cols = columns::parse(&csv, &file, Some(&dtypes)).map_err(PyValueError::new_err)?;
            dict.set_item(i, columns::to_dict(py, cols)?)?;
        }
        Ok(dict)
    }

    /// summary.json's text.
    fn summary_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.run.outputs().summary())
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Writes the folder `amnav run` writes; returns the number of pictures drawn.
    #[pyo3(signature = (out, force = false))]
    fn save(&self, py: Python<'_>, out: PathBuf, force: bool) -> PyResult<usize> {
        let run = &self.run;
        py.detach(|| {
            run.save(&out, force)?;
            amnav_render::draw_run(run, &out)
        })
        .map_err(to_py)
    }

    /// Decisions made, and the seconds the engine took.
    #[getter]
    fn decisions(&self) -> u64 {
        self.run.outcome.decisions
    }

    #[getter]
    fn seconds(&self) -> f64 {
        self.run.outcome.seconds
    }

    /// The engine that ran it, in one line.
    #[getter]
    fn backend(&self) -> String {
        serde_json::to_string(&self.run.backend).unwrap_or_default()
    }
}

/// A curriculum that has run: what its folder holds, and its table.
#[pyclass(name = "NativeCurriculum", module = "amnav._amnav", frozen)]
struct PyCurriculum {
    request: amnav::CurriculumRequest,
    curriculum: amnav::Curriculum,
    outcome: amnav::CurriculumOutcome,
}

#[pymethods]
impl PyCurriculum {
    /// Writes the folder `amnav run --train-worlds ... --out DIR` writes.
    fn save(&self, py: Python<'_>, out: PathBuf, force: bool) -> PyResult<()> {
        let (request, curriculum, outcome) = (&self.request, &self.curriculum, &self.outcome);
        py.detach(|| {
            let mut folder = request.claim(curriculum, &out, force)?;
            request.write_into(curriculum, outcome, &mut folder)
        })
        .map_err(to_py)
    }

    /// The evaluation's table, as the command line prints it.
    #[getter]
    fn table(&self) -> String {
        amnav::table(&self.request.summary(&self.curriculum, &self.outcome))
    }

    /// Decisions over every batch.
    #[getter]
    fn decisions(&self) -> u64 {
        self.outcome.decisions
    }

    /// Seconds spent stepping.
    #[getter]
    fn seconds(&self) -> f64 {
        self.outcome.seconds
    }
}

/// Trains in a family's worlds ⟨train_worlds⟩ and evaluates in its worlds ⟨worlds⟩ (each
/// `A..B`), as the options `options` (keyword to value) ask; `family` is a Family, a family
/// file or a shipped family's name. See `amnav.curriculum`.
#[pyfunction]
#[pyo3(signature = (family, options, progress))]
fn run_curriculum(
    py: Python<'_>,
    family: &Bound<'_, PyAny>,
    options: &Bound<'_, PyDict>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyCurriculum> {
    let given = options::given(&amnav::options::RUN, options)?;
    // A Family, or a family file or shipped family's name, found once the options are checked.
    let family = match family.cast::<PyFamily>() {
        Ok(family) => Ok(family.borrow().family.clone()),
        Err(_) => Err(family.extract::<PathBuf>()?),
    };
    let request = amnav::CurriculumRequest::from_options(&given, || match family {
        Ok(family) => Ok(family),
        Err(path) => amnav::CurriculumRequest::family_at(&path),
    })
    .map_err(to_py)?;
    let spec = amnav::engine_spec(&given).map_err(to_py)?;
    let pool = watch::pool(spec.threads)?;
    let engine = engine(&spec)?;
    let worlds = (request.train.len() + request.eval.len()) as u64;
    let total = request.seeds.len() as u64 * worlds;
    let (curriculum, outcome) = watch::watched(py, total, progress, |reporter, stop| {
        pool.install(|| {
            let curriculum = request.draw(&|| {}, &stop)?;
            let options = amnav::RunOptions {
                progress: Some(reporter),
                stop: Some(stop),
                ..amnav::RunOptions::default()
            };
            let outcome = amnav::run_curriculum(engine.as_ref(), &curriculum, &options)?;
            Ok((curriculum, outcome))
        })
    })?;
    Ok(PyCurriculum {
        request,
        curriculum,
        outcome,
    })
}

/// Runs one batch of `worlds` (one, or worlds of one family) as the options `options`
/// (keyword to value) ask; see `amnav.run`.
#[pyfunction]
#[pyo3(signature = (worlds, options, progress))]
fn run_batch(
    py: Python<'_>,
    worlds: Vec<PyWorld>,
    options: &Bound<'_, PyDict>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyRun> {
    let given = options::given(&amnav::options::RUN, options)?;
    let family = worlds.first().and_then(|w| w.family.clone());
    if worlds.len() > 1
        && !worlds
            .iter()
            .all(|w| w.family.is_some() && w.family == family)
    {
        return Err(PyValueError::new_err(
            "worlds: several worlds must all come from one family (Family.worlds)",
        ));
    }
    let worlds = worlds.into_iter().map(|w| w.world).collect();
    let family = family.map(|f| f.as_str().to_owned());
    let request = RunRequest::from_options(worlds, family, &given).map_err(to_py)?;
    let spec = amnav::engine_spec(&given).map_err(to_py)?;
    let pool = watch::pool(spec.threads)?;
    let engine = engine(&spec)?;
    let total = (request.seeds.len() * request.worlds.len()) as u64;
    let run = watch::watched(py, total, progress, |reporter, stop| {
        pool.install(|| request.run(engine.as_ref(), reporter, Some(stop)))
    })?;
    Ok(PyRun { run })
}

/// Runs the sweep the options `options` (keyword to value) ask for into ⟨out⟩, resuming it;
/// returns (cells.csv as columns or None while cells remain, the summary table, the folder,
/// whether every cell is done).
#[pyfunction]
#[pyo3(signature = (options, progress))]
fn sweep<'py>(
    py: Python<'py>,
    options: &Bound<'py, PyDict>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let given = options::given(&amnav::options::SWEEP, options)?;
    // A pool of its own for the plan, as every long call here (`watch::pool`).
    let pool = watch::pool(None)?;
    let request = py
        .detach(|| pool.install(|| amnav::SweepRequest::from_options(&given)))
        .map_err(to_py)?;
    // The sweep opens its own backend and runs on its own threads.
    request.options.engine.check().map_err(to_py)?;
    let render = request.pictures;
    let report = watch::watched(py, 0, progress, |reporter, stop| {
        amnav::run_sweep(
            &request.plan,
            &amnav::SweepOptions {
                reporter: Some(reporter),
                stop: Some(stop),
                ..request.options.clone()
            },
        )
    })?;
    if let (Some(size), true) = (render, report.finished) {
        py.detach(|| amnav_render::render_folder(&report.dir, size, None))
            .map_err(to_py)?;
    }
    let dict = PyDict::new(py);
    let columns = match &report.cells_csv {
        Some(bytes) => Some(cells_columns(py, &report.dir, bytes)?),
        None => None,
    };
    dict.set_item("columns", columns)?;
    dict.set_item("table", report.table)?;
    dict.set_item("dir", report.dir)?;
    dict.set_item("finished", report.finished)?;
    dict.set_item("cells", report.cells)?;
    dict.set_item("skipped", report.skipped)?;
    dict.set_item("decisions", report.decisions)?;
    dict.set_item("seconds", report.seconds)?;
    Ok(dict)
}

/// A finished sweep folder's cells.csv, as columns, from the bytes the sweep wrote there (read
/// under its lock: the folder may be rewritten since by an identical sweep).
fn cells_columns<'py>(
    py: Python<'py>,
    dir: &std::path::Path,
    bytes: &[u8],
) -> PyResult<Bound<'py, PyDict>> {
    let cells = dir.join(amnav::schema::CELLS_CSV);
    columns::to_dict(
        py,
        columns::parse(bytes, &cells.display().to_string(), None).map_err(PyValueError::new_err)?,
    )
}

/// How many cells a sweep has, without running it: the number of parts an executor can be
/// given (`amnav.sweep(..., executor=)`).
#[pyfunction]
#[pyo3(signature = (options))]
fn sweep_cells(py: Python<'_>, options: &Bound<'_, PyDict>) -> PyResult<usize> {
    let given = options::given(&amnav::options::SWEEP, options)?;
    // A pool of its own, as every long call here (`watch::pool`).
    let pool = watch::pool(None)?;
    py.detach(|| pool.install(|| amnav::SweepRequest::from_options(&given)))
        .map(|request| request.plan.cells.len())
        .map_err(to_py)
}

/// Merges the `count` shard folders of the sweep in `out` (`out/shard-I-of-N/`) into `out`,
/// as `amnav merge`; returns (cells.csv as columns, the summary table, the folder).
#[pyfunction]
#[pyo3(signature = (out, count, force))]
fn merge_shards<'py>(
    py: Python<'py>,
    out: PathBuf,
    count: usize,
    force: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let dirs: Vec<PathBuf> = (0..count)
        .map(|index| out.join(amnav::Shard { index, count }.folder()))
        .collect();
    let merged = py
        .detach(|| amnav::merge_sweeps(&dirs, &out, force))
        .map_err(to_py)?;
    let dict = PyDict::new(py);
    dict.set_item("columns", cells_columns(py, &out, &merged.cells_csv)?)?;
    dict.set_item("table", merged.table)?;
    dict.set_item("dir", out)?;
    Ok(dict)
}

/// Runs the same batch on the CPU path and the GPU and compares them, as `check`'s options
/// `options` (keyword to value) ask, of `worlds` (every shipped world when None).
#[pyfunction]
#[pyo3(signature = (worlds, options))]
fn check<'py>(
    py: Python<'py>,
    worlds: Option<Vec<PyWorld>>,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let given = options::given(&amnav::options::CHECK, options)?;
    let worlds = worlds.map(|worlds| worlds.into_iter().map(|w| w.world).collect());
    let request = amnav::CheckRequest::from_options(worlds, &given).map_err(to_py)?;
    py.detach(|| request.batch()?.compile()).map_err(to_py)?;
    let gpu = engine(&amnav::EngineSpec {
        backend: BackendChoice::Gpu,
        api: request.api,
        threads: None,
    })?;
    let report = py
        .detach(|| request.run(gpu.as_ref(), false))
        .map_err(to_py)?;
    let dict = PyDict::new(py);
    dict.set_item("identical", report.difference.is_none())?;
    dict.set_item("instances", report.instances)?;
    dict.set_item("trials", report.trials)?;
    dict.set_item("adapter", report.adapter)?;
    dict.set_item("difference", report.difference)?;
    Ok(dict)
}

/// Every GPU adapter wgpu finds, best first, as JSON objects.
#[pyfunction]
fn adapters(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let found = py.detach(amnav::adapters);
    let texts: Vec<String> = found
        .iter()
        .map(|a| serde_json::to_string(a).unwrap_or_default())
        .collect();
    PyList::new(py, texts)
}

/// Pictures not drawn, each with why.
type NotDrawn = Vec<(String, String)>;

/// Redraws every picture a run or sweep folder's data allows, as the options `options`
/// (keyword to value: ⟨dir⟩, ⟨image_size⟩, ⟨animate⟩, ...) ask; returns (written, not drawn).
#[pyfunction]
#[pyo3(signature = (options))]
fn render(py: Python<'_>, options: &Bound<'_, PyDict>) -> PyResult<(Vec<String>, NotDrawn)> {
    let given = options::given(&amnav::options::RENDER, options)?;
    let request = amnav::RenderRequest::from_options(&given).map_err(to_py)?;
    let (dir, image_size, animate) = (&request.dir, request.image_size, &request.animation);
    let rendered = py
        .detach(|| amnav_render::render_folder(dir, image_size, animate.as_ref()))
        .map_err(to_py)?;
    Ok((
        rendered
            .written
            .iter()
            .map(|p| p.display().to_string())
            .collect(),
        rendered.not_drawn,
    ))
}

/// A command's options as `(name, kind, default, help, takes, keyword)`: kind is flag, value,
/// many or positional; default is the text the command line shows, or None; takes is text,
/// count, seeds or choice; keyword is Python's name for it, or None where Python takes it
/// otherwise (the first argument, or a tuple of another keyword's).
type FieldRow = (
    &'static str,
    &'static str,
    Option<&'static str>,
    String,
    &'static str,
    Option<&'static str>,
);

/// A command's options, as the Python package builds its signature from them.
fn fields(fields: &[amnav::options::Field]) -> Vec<FieldRow> {
    use amnav::options::{FieldKind, Keyword, Takes};
    fields
        .iter()
        .map(|f| {
            let kind = match f.kind {
                FieldKind::Flag => "flag",
                FieldKind::Value => "value",
                FieldKind::Many => "many",
                FieldKind::Positional => "positional",
            };
            let takes = match f.takes {
                Takes::Text => "text",
                Takes::Count => "count",
                Takes::Seeds => "seeds",
                Takes::Choice(_) => "choice",
            };
            (
                f.name,
                kind,
                f.default,
                amnav::word(f.help, &errors::keyword),
                takes,
                match f.python {
                    Keyword::Same => Some(f.name),
                    Keyword::As(name) => Some(name),
                    Keyword::Not(_) => None,
                },
            )
        })
        .collect()
}

/// The parameter table: (key, default, allowed values, meaning) for every key.
#[pyfunction]
fn parameters() -> Vec<(&'static str, String, String, &'static str)> {
    amnav::PARAMS
        .iter()
        .map(|p| (p.name, p.default_text(), p.allowed(), p.doc))
        .collect()
}

#[pymodule]
fn _amnav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // A process forked from this one knows its rayon pool is gone (`amnav::forked`).
    amnav::note_process();
    // What the library prints names an option as Python's keyword.
    amnav::stdout::spell_options_as(errors::keyword);
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("OBSERVATION_FIELDS", amnav::OBSERVATION_FIELDS.to_vec())?;
    m.add("SIGNALS", amnav::Signals::NAMES.to_vec())?;
    m.add("MAX_ENVS", amnav::MAX_ENVS)?;
    m.add("DEFAULT_IMAGE_SIZE", amnav::DEFAULT_IMAGE_SIZE)?;
    m.add("RUN_FIELDS", fields(&amnav::options::RUN))?;
    m.add("SWEEP_FIELDS", fields(&amnav::options::SWEEP))?;
    m.add("RENDER_FIELDS", fields(&amnav::options::RENDER))?;
    m.add("CHECK_FIELDS", fields(&amnav::options::CHECK))?;
    m.add_class::<PyWorld>()?;
    m.add_class::<PyFamily>()?;
    m.add_class::<PyRun>()?;
    m.add_class::<PyCurriculum>()?;
    m.add_class::<session::PySession>()?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(run_curriculum, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_cells, m)?)?;
    m.add_function(wrap_pyfunction!(merge_shards, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(adapters, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    errors::register(m)?;
    Ok(())
}
