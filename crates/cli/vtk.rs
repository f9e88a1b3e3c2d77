//! ParaView output: VTK XML PolyData frames (`.vtp`, one vertex per particle) and a `.pvd`
//! collection that lists them with their simulated times. The arrays are raw little-endian
//! binary in the file's appended section (VTK's `format="appended"`, `encoding="raw"`, 64-bit
//! block headers), with every value at full precision (positions and fields in `Float64`,
//! 89 bytes a particle), written and read without formatting or parsing text. Every file is
//! written to a temporary name and renamed. `assets/paraview/mrmps_view.py` opens a
//! run's collection with the fluid coloured by pressure.

use mrmps_engine::sim::ParticleRow;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The frames written so far and where.
pub struct VtkWriter {
    dir: PathBuf,
    pvd: PathBuf,
    frames: Vec<(f64, String)>,
    pressure_scale_pa: f64,
    radius_m: Vec<f32>,
}

impl VtkWriter {
    /// Frames go to `out/vtk/`, the collection to `out/particles.pvd`; `pressure_scale_pa`
    /// (`rho0 g H`, the hydrostatic pressure at the bottom of the initial water) goes into each
    /// frame's field data, for a colour range that does not come from the first frame;
    /// `spacing_m[k]` is level `k`'s particle spacing (a particle's `radius_m` is half of it).
    pub fn create(out: &Path, pressure_scale_pa: f64, spacing_m: &[f64]) -> std::io::Result<Self> {
        let dir = out.join("vtk");
        std::fs::create_dir_all(&dir)?;
        let radius_m = spacing_m.iter().map(|s| (0.5 * s) as f32).collect();
        Ok(Self { dir, pvd: out.join("particles.pvd"), frames: Vec::new(), pressure_scale_pa, radius_m })
    }

    /// Writes the frame of `step` at time `t` and rewrites the collection.
    pub fn frame(&mut self, step: u64, t: f64, rows: &[ParticleRow], n0: f64) -> std::io::Result<()> {
        let name = format!("frame_{step:08}.vtp");
        if self.frames.last().is_some_and(|(_, f)| *f == name) {
            return Ok(());
        }
        crate::run::write_atomic(&self.dir.join(&name), polydata(rows, n0, t, self.pressure_scale_pa, &self.radius_m))?;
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

/// The appended section of a file being built: each array a block of a `UInt64` byte count and
/// the values, little-endian; `offset` of the next block from the section's start.
struct Appended {
    xml: String,
    data: Vec<u8>,
}

impl Appended {
    /// Declares an array (type `ty`, `components` per tuple) and appends its block.
    fn array(&mut self, indent: &str, ty: &str, name: Option<&str>, components: usize, bytes: &[u8]) {
        self.block(indent, ty, name, &format!("NumberOfComponents=\"{components}\""), bytes);
    }

    /// Declares an array with the attribute `shape` (its components or tuples) and appends its
    /// block.
    fn block(&mut self, indent: &str, ty: &str, name: Option<&str>, shape: &str, bytes: &[u8]) {
        let name = name.map(|n| format!(" Name=\"{n}\"")).unwrap_or_default();
        let offset = self.data.len();
        let _ = writeln!(self.xml, "{indent}<DataArray type=\"{ty}\"{name} {shape} format=\"appended\" offset=\"{offset}\"/>");
        self.data.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        self.data.extend_from_slice(bytes);
    }
}

fn f64s(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(f64::to_le_bytes).collect()
}

fn i32s(v: impl Iterator<Item = i32>) -> Vec<u8> {
    v.flat_map(i32::to_le_bytes).collect()
}

/// One frame as VTK XML PolyData: points (z = 0), one vertex cell each, the point fields `id`
/// (the particle's index in the world's order: the same particle in every frame and after a
/// restart), `velocity` (m/s, 3 components), `pressure` (Pa), `number_density` (`n / n0`),
/// `level`, `role` (`Role::code`: 0 fluid, 1 wall, 2 ghost, 3 moving wall, 4 moving ghost) and
/// `free_surface` (0/1), `radius_m` (half the particle's spacing, `Float32`: the size for
/// ParaView's Point Gaussian representation, `radius_m[level]`), and the field data
/// `TimeValue` (s, ParaView's name for a frame's time) and `pressure_scale_pa`.
pub fn polydata(rows: &[ParticleRow], n0: f64, t: f64, pressure_scale_pa: f64, radius_m: &[f32]) -> Vec<u8> {
    let n = rows.len();
    let mut a = Appended { xml: String::new(), data: Vec::with_capacity(n * 100) };
    let _ =
        writeln!(a.xml, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">");
    a.xml.push_str("  <PolyData>\n    <FieldData>\n");
    for (name, v) in [("TimeValue", t), ("pressure_scale_pa", pressure_scale_pa)] {
        a.block("      ", "Float64", Some(name), "NumberOfTuples=\"1\"", &v.to_le_bytes());
    }
    a.xml.push_str("    </FieldData>\n");
    let _ = writeln!(a.xml, "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">");
    let (outer, inner) = ("      ", "        ");
    let _ = writeln!(a.xml, "{outer}<Points>");
    a.array(inner, "Float64", None, 3, &f64s(rows.iter().flat_map(|r| [r.position.x, r.position.y, 0.0])));
    let _ = writeln!(a.xml, "{outer}</Points>\n{outer}<Verts>");
    a.array(inner, "Int32", Some("connectivity"), 1, &i32s(0..n as i32));
    a.array(inner, "Int32", Some("offsets"), 1, &i32s(1..=n as i32));
    let _ = writeln!(a.xml, "{outer}</Verts>\n{outer}<PointData Scalars=\"pressure\" Vectors=\"velocity\">");
    a.array(inner, "Int32", Some("id"), 1, &i32s(0..n as i32));
    a.array(inner, "Float64", Some("velocity"), 3, &f64s(rows.iter().flat_map(|r| [r.velocity.x, r.velocity.y, 0.0])));
    a.array(inner, "Float64", Some("pressure"), 1, &f64s(rows.iter().map(|r| r.pressure)));
    a.array(inner, "Float64", Some("number_density"), 1, &f64s(rows.iter().map(|r| r.number_density / n0)));
    a.array(inner, "Int32", Some("level"), 1, &i32s(rows.iter().map(|r| i32::from(r.level))));
    a.array(inner, "Int32", Some("role"), 1, &i32s(rows.iter().map(|r| i32::from(r.role.code()))));
    a.array(inner, "UInt8", Some("free_surface"), 1, &rows.iter().map(|r| u8::from(r.free_surface)).collect::<Vec<u8>>());
    a.array(inner, "Float32", Some("radius_m"), 1, &rows.iter().flat_map(|r| radius_m[r.level as usize].to_le_bytes()).collect::<Vec<u8>>());
    let _ = writeln!(a.xml, "{outer}</PointData>\n    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">");
    let mut out = a.xml.into_bytes();
    out.extend_from_slice(b"   _");
    out.extend_from_slice(&a.data);
    out.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
    out
}
