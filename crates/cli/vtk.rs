//! ParaView output: VTK XML PolyData frames (`.vtp`, one vertex per particle) and a `.pvd`
//! collection that lists them with their simulated times. ASCII, so that any VTK reader and a
//! text editor can open them. Every file is written to a temporary name and renamed.

use mrmps_engine::sim::ParticleRow;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The frames written so far and where.
pub struct VtkWriter {
    dir: PathBuf,
    pvd: PathBuf,
    frames: Vec<(f64, String)>,
}

impl VtkWriter {
    /// Frames go to `out/vtk/`, the collection to `out/particles.pvd`.
    pub fn create(out: &Path) -> std::io::Result<Self> {
        let dir = out.join("vtk");
        std::fs::create_dir_all(&dir)?;
        Ok(Self { dir, pvd: out.join("particles.pvd"), frames: Vec::new() })
    }

    /// Writes the frame of `step` at time `t` and rewrites the collection.
    pub fn frame(&mut self, step: u64, t: f64, rows: &[ParticleRow], n0: f64) -> std::io::Result<()> {
        let name = format!("frame_{step:08}.vtp");
        if self.frames.last().is_some_and(|(_, f)| *f == name) {
            return Ok(());
        }
        crate::run::write_atomic(&self.dir.join(&name), polydata(rows, n0))?;
        self.frames.push((t, name));
        let mut pvd =
            String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n");
        for (t, f) in &self.frames {
            let _ = writeln!(pvd, "    <DataSet timestep=\"{t:.9}\" part=\"0\" file=\"vtk/{f}\"/>");
        }
        pvd.push_str("  </Collection>\n</VTKFile>\n");
        crate::run::write_atomic(&self.pvd, &pvd)
    }
}

/// One frame as VTK XML PolyData: points (z = 0), one vertex cell each, and the point fields
/// `velocity` (m/s, 3 components), `pressure` (Pa), `number_density` (`n / n0`), `level`,
/// `role` (`Role::code`: 0 fluid, 1 wall, 2 ghost, 3 moving wall, 4 moving ghost) and
/// `free_surface` (0/1).
pub fn polydata(rows: &[ParticleRow], n0: f64) -> String {
    let n = rows.len();
    let mut s = String::with_capacity(n * 160);
    let _ = writeln!(s, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">");
    let _ = writeln!(
        s,
        "  <PolyData>\n    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    s.push_str("      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for r in rows {
        let _ = writeln!(s, "{} {} 0", r.position.x, r.position.y);
    }
    s.push_str("        </DataArray>\n      </Points>\n      <Verts>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for k in 0..n {
        let _ = writeln!(s, "{k}");
    }
    s.push_str("        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for k in 1..=n {
        let _ = writeln!(s, "{k}");
    }
    s.push_str("        </DataArray>\n      </Verts>\n      <PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    s.push_str("        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for r in rows {
        let _ = writeln!(s, "{} {} 0", r.velocity.x, r.velocity.y);
    }
    let scalar = |s: &mut String, ty: &str, name: &str, v: &mut dyn Iterator<Item = String>| {
        let _ = writeln!(s, "        </DataArray>\n        <DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">");
        for x in v {
            s.push_str(&x);
            s.push('\n');
        }
    };
    scalar(&mut s, "Float64", "pressure", &mut rows.iter().map(|r| r.pressure.to_string()));
    scalar(&mut s, "Float64", "number_density", &mut rows.iter().map(|r| (r.number_density / n0).to_string()));
    scalar(&mut s, "Int32", "level", &mut rows.iter().map(|r| r.level.to_string()));
    scalar(&mut s, "Int32", "role", &mut rows.iter().map(|r| r.role.code().to_string()));
    scalar(&mut s, "UInt8", "free_surface", &mut rows.iter().map(|r| u8::from(r.free_surface).to_string()));
    s.push_str("        </DataArray>\n      </PointData>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    s
}
