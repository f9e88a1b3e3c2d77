//! Issue 5: the outputs read back by real clients. A Python virtual environment under
//! `target/readback-venv` gets the `rerun-sdk` package of the same version as the `rerun`
//! crate (it ships the official `rerun` command-line tool) and the `vtk` package, from PyPI, on
//! first use; then
//!
//! - a saved `.rrd` of `mrmps run scenes/dam_break_mr.ron --until 0.05 --rerun save=...` must
//!   pass `rerun rrd verify`, and the fluid positions of its last frame and its `probes/front`
//!   series, read with the SDK's `RrdReader`, must match `final_particles.csv` and `front.csv`
//!   of the same run (to f32 precision, the viewer's);
//! - a saved `.rrd` of `mrmps run scenes/dam_break.ron --until 0.01`, read back with the SDK,
//!   must draw the floor's ghost particles below the water in its 2D view (issue 14: the view
//!   draws y downwards, so the recording mirrors y under `world`), carry its blueprint (the
//!   particle view, the energy, health and probe plots) and, on every point of the last frame,
//!   the particle's id, pressure, speed, `n/n0` (to f32 precision, the viewer's), level, role and
//!   free-surface flag as `final_particles.csv` has them;
//! - the VTK frames of the MR run (`--vtk 200`, binary: raw appended arrays) must be read by
//!   VTK's own XML PolyData reader with the run's particle count and, for the last frame, every
//!   array of `final_particles.csv` (id, positions, velocities, pressures, `n/n0`, levels, roles,
//!   free-surface flags) with the same values.
//!
//! The viewer's usage analytics stay off (`CI=1`, and a configuration folder of its own).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The rerun-sdk version: the same as the `rerun` crate's (Cargo.toml pins `=0.36.3`).
const RERUN_SDK: &str = "rerun-sdk==0.36.3";

fn python() -> &'static Path {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let venv = common::root().join("target/readback-venv");
        let py = venv.join("bin/python");
        let ready = venv.join(".ready-0.36.3");
        if !ready.exists() {
            let ok = Command::new("python3").args(["-m", "venv"]).arg(&venv).status().expect("python3 is needed for the read-back tests");
            assert!(ok.success(), "python3 -m venv failed");
            // No wheel cache: the two wheels are some hundred megabytes, and a copy of each in
            // pip's cache only doubles what the disk must hold (a CI run once failed on it).
            let ok = Command::new(&py).args(["-m", "pip", "install", "--quiet", "--no-cache-dir", RERUN_SDK, "vtk"]).status().unwrap();
            assert!(ok.success(), "pip install {RERUN_SDK} vtk failed (PyPI reachable? disk space for the venv under target/?)");
            std::fs::write(&ready, "").unwrap();
        }
        py
    })
}

fn quiet(cmd: &mut Command) -> &mut Command {
    let cfg = std::env::temp_dir().join(format!("mrmps-readback-config-{}", std::process::id()));
    cmd.env("CI", "1").env("XDG_CONFIG_HOME", cfg).env("RERUN_ANALYTICS", "0")
}

/// Runs `mrmps run SCENE --until UNTIL --threads 2 --force` with `extra` arguments, the outputs in
/// `DIR/out` and the viewer log saved to `DIR/run.rrd`, `DIR` a fresh folder named after `tag`.
fn saved_run(tag: &str, scene: &str, until: &str, extra: &[&str]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mrmps-readback{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let o = quiet(&mut Command::new(env!("CARGO_BIN_EXE_mrmps")))
        .args(["run", scene, "--until", until, "--threads", "2", "--force"])
        .args(extra)
        .arg("--out")
        .arg(dir.join("out"))
        .arg(format!("--rerun=save={}", dir.join("run.rrd").display()))
        .current_dir(common::root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    dir
}

/// Runs the multi-resolution dam break to 0.05 s with the viewer log saved and VTK frames, once.
fn run_once() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| saved_run("", "scenes/dam_break_mr.ron", "0.05", &["--vtk", "200"]))
}

/// Runs the single-resolution dam break to 0.01 s with the viewer log saved, once.
fn run_dam_break_once() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| saved_run("-sr", "scenes/dam_break.ron", "0.01", &[]))
}

fn python_check(script: &str, args: &[&Path]) -> String {
    let o = quiet(&mut Command::new(python())).arg("-c").arg(script).args(args).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}\n{}", String::from_utf8_lossy(&o.stderr));
    out
}

#[test]
fn saved_rrd_is_verified_and_read_back_by_the_official_tools() {
    let dir = run_once();
    let rrd = dir.join("run.rrd");
    let rerun = python().parent().unwrap().join("rerun");
    let o = quiet(&mut Command::new(&rerun)).args(["rrd", "verify"]).arg(&rrd).output().unwrap();
    assert!(o.status.success(), "rerun rrd verify: {}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let out = python_check(READ_RRD, &[&rrd, &dir.join("out/final_particles.csv"), &dir.join("out/front.csv")]);
    println!("{out}");
}

#[test]
fn dam_break_recording_is_drawn_the_right_way_up_with_its_layout_and_values() {
    let dir = run_dam_break_once();
    let out = python_check(READ_VIEW, &[&dir.join("run.rrd"), &dir.join("out/final_particles.csv")]);
    println!("{out}");
}

#[test]
fn vtk_frames_are_read_by_vtk() {
    let dir = run_once();
    let out = python_check(READ_VTK, &[&dir.join("out/particles.pvd"), &dir.join("out/final_particles.csv")]);
    println!("{out}");
}

/// Reads the last frame of `/world/particles/fluid/level0` and `.../level1` and the
/// `probes/front` series, and compares them with the run's CSV files.
const READ_RRD: &str = r#"
import sys, csv
import numpy as np
import rerun.experimental as rx
rrd, final_csv, front_csv = sys.argv[1:4]
chunks = list(rx.RrdReader(rrd).stream())
def column(batch, suffix):
    for name in batch.schema.names:
        if name.endswith(suffix):
            return batch.column(name)
    return None
# Last logged positions of each fluid level, and the front series.
last = {}
front = []
for ch in chunks:
    b = ch.to_record_batch()
    path = b.schema.metadata.get(b"rerun:entity_path", b"").decode() if b.schema.metadata else ""
    t = column(b, "sim_time")
    if path.startswith("/world/particles/fluid/"):
        pos = column(b, "Points2D:positions")
        # The points' values come in chunks of their own.
        for k in range(b.num_rows if pos is not None else 0):
            when = t[k].value if t is not None else 0
            if pos[k].is_valid and (path not in last or when >= last[path][0]):
                last[path] = (when, np.array(pos[k].values.to_pylist(), dtype=np.float32))
    if path == "/probes/front":
        sc = column(b, "Scalars:scalars")
        for k in range(b.num_rows):
            front.append((t[k].value / 1e9, sc[k].values.to_pylist()[0]))
assert last, "no fluid positions in the recording"
rows = list(csv.DictReader(open(final_csv)))
for level in ("0", "1"):
    path = f"/world/particles/fluid/level{level}"
    want = np.array([(float(r["x_m"]), float(r["y_m"])) for r in rows if r["role"] == "fluid" and r["level"] == level], dtype=np.float32)
    got = last[path][1].reshape(-1, 2)
    assert got.shape == want.shape, (path, got.shape, want.shape)
    assert np.array_equal(got, want), (path, np.abs(got - want).max())
    print(f"{path}: {len(got)} positions at t = {last[path][0] / 1e9:.4f} s equal final_particles.csv")
series = [(float(r["t_s"]), float(r["x_m"])) for r in csv.DictReader(open(front_csv))]
front.sort()
assert len(front) == len(series), (len(front), len(series))
for (ta, xa), (tb, xb) in zip(front, series):
    assert abs(ta - tb) < 1e-9 and xa == xb, ((ta, xa), (tb, xb))
print(f"probes/front: {len(front)} samples equal front.csv")
"#;

/// Reads every frame of the collection with vtkXMLPolyDataReader; checks the count of each and
/// the fields of the last against final_particles.csv.
const READ_VTK: &str = r#"
import sys, csv, os
import xml.etree.ElementTree as ET
import numpy as np
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
from vtkmodules.util.numpy_support import vtk_to_numpy
pvd, final_csv = sys.argv[1:3]
rows = list(csv.DictReader(open(final_csv)))
frames = [(float(d.get("timestep")), d.get("file")) for d in ET.parse(pvd).getroot().iter("DataSet")]
assert len(frames) >= 2, frames
for t, f in frames:
    r = vtkXMLPolyDataReader()
    r.SetFileName(os.path.join(os.path.dirname(pvd), f))
    r.Update()
    out = r.GetOutput()
    assert out.GetNumberOfPoints() == len(rows), (f, out.GetNumberOfPoints(), len(rows))
    assert out.GetNumberOfVerts() == len(rows)
text = open(os.path.join(os.path.dirname(pvd), frames[-1][1]), "rb").read()
assert b'format="appended"' in text and b'encoding="raw"' in text and b'format="ascii"' not in text, "not a raw binary frame"
pts = vtk_to_numpy(out.GetPoints().GetData())
pd = out.GetPointData()
arr = lambda name: vtk_to_numpy(pd.GetArray(name))
codes = {"fluid": 0, "wall": 1, "ghost": 2, "moving_wall": 3, "moving_ghost": 4}
col = lambda key, f=float: np.array([f(r[key]) for r in rows])
assert np.array_equal(arr("id"), col("id", int)) and np.array_equal(arr("id"), np.arange(len(rows)))
assert np.array_equal(pts[:, 0], col("x_m")) and np.array_equal(pts[:, 1], col("y_m")) and not pts[:, 2].any()
assert np.array_equal(arr("velocity")[:, 0], col("u_m_s")) and np.array_equal(arr("velocity")[:, 1], col("v_m_s"))
assert np.array_equal(arr("pressure"), col("p_pa"))
assert np.array_equal(arr("number_density"), col("n_over_n0"))
assert np.array_equal(arr("level"), col("level", int))
assert np.array_equal(arr("free_surface"), col("free_surface", int))
assert list(arr("role")) == [codes[r["role"]] for r in rows]
field = out.GetFieldData()
t_last = vtk_to_numpy(field.GetArray("TimeValue"))[0]
assert abs(t_last - frames[-1][0]) < 1e-9, (t_last, frames[-1][0])
assert vtk_to_numpy(field.GetArray("pressure_scale_pa"))[0] > 0
print(f"{len(frames)} binary frames of {len(rows)} points read by vtkXMLPolyDataReader; last frame (t = {frames[-1][0]} s): id and 8 arrays equal final_particles.csv")
"#;

/// Reads the dam break's recording and blueprint: the mirror of y and what the 2D view draws,
/// the layout, and the values on the points of the last frame against final_particles.csv.
const READ_VIEW: &str = r#"
import sys, csv
import numpy as np
import rerun.experimental as rx
rrd, final_csv = sys.argv[1:3]
reader = rx.RrdReader(rrd)
def batches(store=None):
    for ch in reader.stream(store=store):
        b = ch.to_record_batch()
        md = b.schema.metadata or {}
        yield md.get(b"rerun:entity_path", b"").decode(), b

# The layout: a 2D view of the world from the root (so that the mirror at /world applies), and
# the plots of the energy, the health series and the probes.
views, containers, panels = {}, [], {}
for path, b in batches(reader.blueprints()[0]):
    if path.startswith("/view/") and "ViewBlueprint:class_identifier" in b.schema.names:
        views.setdefault(path, {})["class"] = b.column("ViewBlueprint:class_identifier")[0].as_py()[0]
        views[path]["origin"] = b.column("ViewBlueprint:space_origin")[0].as_py()[0]
    if path.endswith("/ViewContents"):
        views.setdefault(path[: -len("/ViewContents")], {})["query"] = b.column("ViewContents:query")[0].as_py()
    if path.startswith("/container/"):
        containers.append(b.column("ContainerBlueprint:contents")[0].as_py())
    if path == "/time_panel":
        panels["timeline"] = b.column("TimePanelBlueprint:timeline")[0].as_py()[0]
spatial = [v for v in views.values() if v.get("class") == "2D"]
assert len(spatial) == 1 and spatial[0]["origin"] == "/" and spatial[0]["query"] == ["/world/**"], spatial
series = [q for v in views.values() if v.get("class") == "TimeSeries" for q in (v.get("query") or []) + [v["origin"]]]
for want in ("/energy", "/stats/dt_us", "/stats/max_speed_m_s", "/stats/n_over_n0_min", "/probes"):
    assert want in series, (want, series)
placed = {c for cs in containers for c in cs}
assert all(p in placed for p in views), "a view outside the layout"
assert panels.get("timeline") == "sim_time", panels

# The last frame of every particle group, and the mirror.
last, scale = {}, None
for path, b in batches():
    if path == "/world" and "Transform3D:scale" in b.schema.names:
        scale = b.column("Transform3D:scale")[0].as_py()[0]
    if not path.startswith("/world/particles/"):
        continue
    t = b.column("sim_time") if "sim_time" in b.schema.names else None
    for k in range(b.num_rows):
        when = t[k].value if t is not None else 0
        for name in b.schema.names:
            if name.startswith("rerun") or name in ("sim_time", "step", "log_time"):
                continue
            cell = b.column(name)[k]
            if cell.is_valid:
                entry = last.setdefault(path, {})
                if name not in entry or when >= entry[name][0]:
                    entry[name] = (when, cell.values)
assert scale is not None, "no transform at /world"
# The 2D view draws a point at screen y = (its y in the view's frame) downwards; /world's
# scale maps the particles' y into it.
drawn_y = lambda y: scale[1] * y
ghost = np.array(last["/world/particles/ghost/level0"]["Points2D:positions"][1].to_pylist()).reshape(-1, 2)
fluid = np.array(last["/world/particles/fluid/level0"]["Points2D:positions"][1].to_pylist()).reshape(-1, 2)
floor = ghost[ghost[:, 1] < 0]
assert len(floor) > 100 and fluid[:, 1].min() > 0, (len(floor), fluid[:, 1].min())
assert drawn_y(floor[:, 1]).min() > drawn_y(fluid[:, 1]).max(), ("floor ghosts not drawn below the water", scale)

# The values each point carries, against final_particles.csv (by id).
rows = list(csv.DictReader(open(final_csv)))
checked = 0
for path, entry in sorted(last.items()):
    pos = np.array(entry["Points2D:positions"][1].to_pylist(), dtype=np.float32).reshape(-1, 2)
    got = {name: entry[name][1].to_pylist() for name in ("id", "pressure_pa", "speed_m_s", "n_over_n0", "free_surface", "level", "role")}
    # One value per point; the group's level and role once for all of them.
    assert all(len(got[v]) == len(pos) for v in ("id", "pressure_pa", "speed_m_s", "n_over_n0", "free_surface")), (path, len(pos))
    assert len(got["level"]) == 1 and len(got["role"]) == 1, path
    f32 = np.float32
    for k, i in enumerate(got["id"]):
        r = rows[i]
        assert int(r["id"]) == i
        assert pos[k, 0] == f32(float(r["x_m"])) and pos[k, 1] == f32(float(r["y_m"])), (path, i)
        # The viewer's precision (f32), as the positions.
        assert f32(got["pressure_pa"][k]) == f32(float(r["p_pa"])) and f32(got["n_over_n0"][k]) == f32(float(r["n_over_n0"])), (path, i)
        speed = float(np.hypot(float(r["u_m_s"]), float(r["v_m_s"])))
        assert abs(got["speed_m_s"][k] - speed) <= 1e-6 * max(speed, 1e-30), (path, i, got["speed_m_s"][k], speed)
        assert str(got["level"][0]) == r["level"] and got["role"][0] == r["role"] and int(got["free_surface"][k]) == int(r["free_surface"]), (path, i)
        checked += 1
assert checked == len(rows), (checked, len(rows))
print(f"2D view of / with /world mirrored (scale {scale}): {len(floor)} floor ghosts drawn below {len(fluid)} fluid particles; "
      f"blueprint of {len(views)} views; {checked} points carry id, pressure, speed, n/n0, level, role and free surface equal to final_particles.csv")
"#;
