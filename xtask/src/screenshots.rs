//! `cargo xtask screenshots [--until S]`: what a user sees, as PNG files in `docs/images/`: the
//! Rerun viewer on a saved recording of the paper dam break (`rerun_dam_break.png`) and
//! ParaView on the same run's VTK frames through `assets/paraview/mrmps_view.py`
//! (`paraview_dam_break.png`), both at t = S (default 0.2 s).
//!
//! What it needs, besides the Rust toolchain: the viewer of `rerun-sdk==0.36.3` (the read-back
//! tests install it into `target/readback-venv`; otherwise `rerun` on the PATH), a display for
//! it (`DISPLAY`, or `Xvfb` here, which is started with the `Composite` extension; Mesa's
//! lavapipe Vulkan driver renders on the CPU), and ParaView's `pvpython` (Debian 12: `apt-get
//! install xvfb mesa-vulkan-drivers paraview`). The viewer's picture comes at twice the window
//! size (its pixels per point) and is halved with Pillow where the venv has it. The 0.36.3
//! viewer panics on its way out after writing the picture; that exit status is not an error.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// Window of the viewer, points; ParaView's picture, pixels.
const VIEWER_SIZE: (u32, u32) = (1400, 800);
const PARAVIEW_SIZE: (u32, u32) = (1400, 700);

fn run_ok(cmd: &mut Command, what: &str) -> Result<(), String> {
    let o = cmd.output().map_err(|e| format!("{what}: {e}"))?;
    if !o.status.success() {
        return Err(format!("{what} failed: {}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)));
    }
    print!("{}", String::from_utf8_lossy(&o.stdout));
    Ok(())
}

/// A display for the viewer: the caller's, or an Xvfb of our own (stopped on drop).
struct Display {
    name: String,
    xvfb: Option<Child>,
}

impl Display {
    fn get() -> Result<Self, String> {
        if let Ok(name) = std::env::var("DISPLAY")
            && !name.is_empty()
        {
            return Ok(Self { name, xvfb: None });
        }
        let name = format!(":{}", 90 + std::process::id() % 100);
        let child = Command::new("Xvfb")
            .args([name.as_str(), "-screen", "0", "1920x1080x24", "+extension", "Composite", "-nolisten", "tcp"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| format!("no DISPLAY and cannot start Xvfb ({e}): apt-get install xvfb"))?;
        std::thread::sleep(std::time::Duration::from_secs(2));
        Ok(Self { name, xvfb: Some(child) })
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        if let Some(c) = &mut self.xvfb {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn venv(root: &Path, exe: &str) -> Option<PathBuf> {
    Some(root.join("target/readback-venv/bin").join(exe)).filter(|p| p.exists())
}

pub fn run(args: &[String]) -> Result<(), String> {
    let until = match args.iter().position(|a| a == "--until") {
        Some(k) => args.get(k + 1).ok_or("--until needs a value")?.parse::<f64>().map_err(|e| e.to_string())?,
        None => 0.2,
    };
    let root = crate::root();
    let mrmps = crate::build_mrmps()?;
    let work = root.join("target/screenshots");
    let out = work.join("dam_break");
    let rrd = work.join("dam_break.rrd");
    std::fs::create_dir_all(&work).map_err(|e| e.to_string())?;
    // Few frames, so that the viewer has loaded them all when it takes its picture.
    run_ok(
        Command::new(&mrmps)
            .args(["run", "scenes/dam_break.ron", "--threads", "2", "--force", "--vtk", "1000", "--rerun-every", "256"])
            .args(["--until", &until.to_string()])
            .arg("--out")
            .arg(&out)
            .arg(format!("--rerun=save={}", rrd.display()))
            .env("CI", "1")
            .current_dir(&root),
        "mrmps run scenes/dam_break.ron",
    )?;
    let images = root.join("docs/images");
    std::fs::create_dir_all(&images).map_err(|e| e.to_string())?;
    let display = Display::get()?;
    let viewer_png = images.join("rerun_dam_break.png");
    let config = work.join("viewer-config");
    let _ = std::fs::remove_dir_all(&config);
    let runtime = work.join("xdg-runtime");
    std::fs::create_dir_all(&runtime).map_err(|e| e.to_string())?;
    let rerun = venv(&root, "rerun").unwrap_or_else(|| PathBuf::from("rerun"));
    let _ = std::fs::remove_file(&viewer_png);
    let o = Command::new(&rerun)
        .args(["--port", "auto", "--window-size", &format!("{}x{}", VIEWER_SIZE.0, VIEWER_SIZE.1), "--screenshot-to"])
        .arg(&viewer_png)
        .arg(&rrd)
        .env("DISPLAY", &display.name)
        // A fresh viewer state, no usage statistics, and no start-up notices over the picture.
        .env("XDG_CONFIG_HOME", &config)
        .env("XDG_RUNTIME_DIR", &runtime)
        .env("CI", "1")
        .env("RERUN_ANALYTICS", "0")
        .env("RUST_LOG", "error")
        .output()
        .map_err(|e| format!("cannot start {} ({e}): pip install rerun-sdk==0.36.3", rerun.display()))?;
    // The 0.36.3 viewer writes the picture and then panics on its way out ("Failed to take
    // store hub from the Viewer"): the picture is what counts.
    if !viewer_png.exists() {
        return Err(format!("the Rerun viewer wrote no picture: {}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)));
    }
    if let Some(py) = venv(&root, "python") {
        let halve = "import sys\nfrom PIL import Image\nim = Image.open(sys.argv[1])\nim.resize((im.width // 2, im.height // 2), Image.LANCZOS).save(sys.argv[1], optimize=True)";
        let _ = Command::new(py).args(["-c", halve]).arg(&viewer_png).status();
    }
    let paraview_png = images.join("paraview_dam_break.png");
    run_ok(
        Command::new("pvpython")
            .arg("--force-offscreen-rendering")
            .arg(root.join("assets/paraview/mrmps_view.py"))
            .arg(&out)
            .args(["--time", &until.to_string(), "--size", &format!("{}x{}", PARAVIEW_SIZE.0, PARAVIEW_SIZE.1), "--screenshot"])
            .arg(&paraview_png)
            .env("DISPLAY", &display.name),
        "pvpython (apt-get install paraview)",
    )?;
    drop(display);
    let date =
        Command::new("date").args(["-u", "+%Y-%m-%d"]).output().map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string()).unwrap_or_default();
    for png in [&viewer_png, &paraview_png] {
        let size = std::fs::metadata(png).map(|m| m.len()).map_err(|e| format!("{}: {e}", png.display()))?;
        println!("{} ({} kB)", png.strip_prefix(&root).unwrap_or(png).display(), size / 1000);
    }
    println!("scenes/dam_break.ron at t = {until} s, made {date}");
    Ok(())
}
