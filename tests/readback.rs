//! Issue 5: the outputs read back by real clients. A Python virtual environment under
//! `target/readback-venv` gets the `rerun-sdk` package of the same version as the `rerun`
//! crate (it ships the official `rerun` command-line tool) and the `vtk` package, from PyPI, on
//! first use; then
//!
//! - a saved `.rrd` of `mrmps run scenes/dam_break_mr.ron --until 0.05 --rerun save=...` must
//!   pass `rerun rrd verify`, and the fluid positions of its last frame and its `probes/front`
//!   series, read with the SDK's `RrdReader`, must match `final_particles.csv` and `front.csv`
//!   of the same run (to f32 precision, the viewer's);
//! - the VTK frames of the same run (`--vtk 200`) must be read by VTK's own XML PolyData reader
//!   with the run's particle count and, for the last frame, the positions, pressures and roles
//!   of `final_particles.csv`.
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
            let ok = Command::new(&py).args(["-m", "pip", "install", "--quiet", RERUN_SDK, "vtk"]).status().unwrap();
            assert!(ok.success(), "pip install {RERUN_SDK} vtk failed");
            std::fs::write(&ready, "").unwrap();
        }
        py
    })
}

fn quiet(cmd: &mut Command) -> &mut Command {
    let cfg = std::env::temp_dir().join(format!("mrmps-readback-config-{}", std::process::id()));
    cmd.env("CI", "1").env("XDG_CONFIG_HOME", cfg).env("RERUN_ANALYTICS", "0")
}

/// Runs the multi-resolution dam break to 0.05 s with the viewer log saved and VTK frames, once.
fn run_once() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("mrmps-readback-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let rrd = dir.join("run.rrd");
        let o = quiet(&mut Command::new(env!("CARGO_BIN_EXE_mrmps")))
            .args(["run", "scenes/dam_break_mr.ron", "--until", "0.05", "--threads", "2", "--vtk", "200", "--force"])
            .arg("--out")
            .arg(dir.join("out"))
            .arg(format!("--rerun=save={}", rrd.display()))
            .current_dir(common::root())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        dir
    })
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
fn vtk_frames_are_read_by_vtk() {
    let dir = run_once();
    let out = python_check(READ_VTK, &[&dir.join("out/particles.pvd"), &dir.join("out/final_particles.csv")]);
    println!("{out}");
}

/// Reads the last frame of `/particles/fluid/level0` and `/particles/fluid/level1` and the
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
    if path.startswith("/particles/fluid/"):
        pos = column(b, "Points2D:positions")
        for k in range(b.num_rows):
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
    path = f"/particles/fluid/level{level}"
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
pts = vtk_to_numpy(out.GetPoints().GetData())
pd = out.GetPointData()
p = vtk_to_numpy(pd.GetArray("pressure"))
role = vtk_to_numpy(pd.GetArray("role"))
vel = vtk_to_numpy(pd.GetArray("velocity"))
n = vtk_to_numpy(pd.GetArray("number_density"))
codes = {"fluid": 0, "wall": 1, "ghost": 2, "moving_wall": 3, "moving_ghost": 4}
want_xy = np.array([(float(r["x_m"]), float(r["y_m"])) for r in rows])
assert np.array_equal(pts[:, :2], want_xy)
assert np.array_equal(p, np.array([float(r["p_pa"]) for r in rows]))
assert np.array_equal(vel[:, 0], np.array([float(r["u_m_s"]) for r in rows]))
assert np.array_equal(n, np.array([float(r["n_over_n0"]) for r in rows]))
assert list(role) == [codes[r["role"]] for r in rows]
print(f"{len(frames)} frames of {len(rows)} points read by vtkXMLPolyDataReader; last frame (t = {frames[-1][0]} s) equals final_particles.csv")
"#;
