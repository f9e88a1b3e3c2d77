//! Prescribed motion of rigid bodies (paper sec. 4.2, Eq. 17): every particle of a body is put
//! at its rest position plus the body's displacement at the end of the step, with the body's
//! velocity, so that the motion is exact at every step and nothing drifts.
//!
//! The kinematics is a small, swappable piece: [`Kinematics`] gives a displacement and a
//! velocity for a time, and [`Motion`] (the scene's enum) picks one. A piston or a wave maker
//! is one more implementation: either a plugin that gives it to a body whose motion is
//! `External` ([`RigidBodies::set_kinematics`]; `crates/example-plugins`, `piston`), or one
//! more variant of `Motion`.

use crate::components::{Position, Velocity};
use crate::params::SimClock;
use crate::scene::{ConvexPolygon, LandslideMotion, Motion, Scene};
use bevy_ecs::prelude::*;
use glam::DVec2;
use std::sync::Arc;

/// A body's motion as a function of time since the start.
pub trait Kinematics: Send + Sync {
    /// Displacement from the rest position at time `t`, m.
    fn displacement(&self, t: f64) -> DVec2;
    /// Velocity at time `t`, m/s.
    fn velocity(&self, t: f64) -> DVec2;
}

impl LandslideMotion {
    /// Direction scaled so that its vertical part is -1.
    fn unit_drop(&self) -> DVec2 {
        DVec2::new(self.direction.0, self.direction.1) / -self.direction.1
    }

    /// Vertical drop without the stop, m: `(c1/c2) ln cosh(c2 t)` in the acceleration phase
    /// (the integral of Eq. 17), then the terminal speed.
    fn free_drop(&self, t: f64) -> f64 {
        let ta = self.accel_time_s;
        let phase = |t: f64| self.c1_m_s / self.c2_per_s * (self.c2_per_s * t).cosh().ln();
        if t <= ta { phase(t.max(0.0)) } else { phase(ta) + self.terminal_m_s * (t - ta) }
    }
}

impl Kinematics for LandslideMotion {
    fn displacement(&self, t: f64) -> DVec2 {
        self.unit_drop() * self.free_drop(t).min(self.stop_drop_m)
    }

    fn velocity(&self, t: f64) -> DVec2 {
        if self.free_drop(t) >= self.stop_drop_m {
            return DVec2::ZERO;
        }
        let v = if t <= self.accel_time_s { self.c1_m_s * (self.c2_per_s * t.max(0.0)).tanh() } else { self.terminal_m_s };
        self.unit_drop() * v
    }
}

/// No motion.
pub struct Still;

impl Kinematics for Still {
    fn displacement(&self, _: f64) -> DVec2 {
        DVec2::ZERO
    }
    fn velocity(&self, _: f64) -> DVec2 {
        DVec2::ZERO
    }
}

impl Motion {
    /// The kinematics of this motion (`External`: at rest; the plugin that moves the body
    /// gives its own to [`RigidBodies`], which the engine reads).
    pub fn kinematics(&self) -> &dyn Kinematics {
        match self {
            Motion::Fixed | Motion::External => &Still,
            Motion::Landslide(m) => m,
        }
    }

    /// Whether it ever moves.
    pub fn moves(&self) -> bool {
        !matches!(self, Motion::Fixed)
    }
}

/// Which body a particle belongs to and where it sits when the body is at rest.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct BodyMember {
    /// Index into [`RigidBodies`].
    pub body: u16,
    /// Position at `t = 0`, m.
    pub rest: DVec2,
}

/// The scene's rigid bodies: name and motion.
#[derive(Resource, Clone, Default)]
pub struct RigidBodies {
    /// In scene order.
    pub bodies: Vec<(String, Motion)>,
    /// Each body's outline at rest (the scene's vertices), for the health guard.
    pub shapes: Vec<ConvexPolygon>,
    /// The kinematics a plugin gave each `External` body (none for the others).
    external: Vec<Option<Arc<dyn Kinematics>>>,
}

impl std::fmt::Debug for RigidBodies {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let moved: Vec<bool> = self.external.iter().map(Option::is_some).collect();
        f.debug_struct("RigidBodies").field("bodies", &self.bodies).field("moved_by_a_plugin", &moved).finish()
    }
}

impl RigidBodies {
    /// The scene's bodies (a validated scene: its outlines are convex).
    pub fn of(scene: &Scene) -> Self {
        Self {
            bodies: scene.bodies.iter().map(|b| (b.name.clone(), b.motion)).collect(),
            shapes: crate::build::polygons(scene),
            external: vec![None; scene.bodies.len()],
        }
    }

    /// Gives the body named `name`, whose motion must be `External`, its kinematics: what a
    /// plugin that moves a body calls in its `build`.
    pub fn set_kinematics(&mut self, name: &str, kinematics: Arc<dyn Kinematics>) -> Result<(), String> {
        let k = self.bodies.iter().position(|(n, _)| n == name).ok_or_else(|| {
            let names: Vec<&str> = self.bodies.iter().map(|(n, _)| n.as_str()).collect();
            format!("no body named {name:?} (bodies: {})", if names.is_empty() { "none".to_string() } else { names.join(", ") })
        })?;
        if self.bodies[k].1 != Motion::External {
            return Err(format!("body {name:?} has motion {:?}; a plugin moves only a body whose motion is External", self.bodies[k].1));
        }
        self.external[k] = Some(kinematics);
        Ok(())
    }

    /// The names of the `External` bodies no plugin has given a motion.
    pub fn unmoved_external(&self) -> Vec<&str> {
        self.bodies.iter().zip(&self.external).filter(|((_, m), k)| *m == Motion::External && k.is_none()).map(|((n, _), _)| n.as_str()).collect()
    }

    /// The kinematics of body `k`.
    pub fn kinematics(&self, k: usize) -> &dyn Kinematics {
        match &self.external[k] {
            Some(ext) => ext.as_ref(),
            None => self.bodies[k].1.kinematics(),
        }
    }

    /// Each body's displacement at time `t`, m.
    pub fn displacements(&self, t: f64) -> Vec<DVec2> {
        (0..self.bodies.len()).map(|k| self.kinematics(k).displacement(t)).collect()
    }

    /// Each body's bounding box displaced by `shift` (from [`Self::displacements`]), `(min,
    /// max)`: a point outside every box is inside no body ([`clear_of_boxes`]).
    pub fn boxes(&self, shift: &[DVec2]) -> Vec<(DVec2, DVec2)> {
        self.shapes.iter().zip(shift).map(|(s, d)| (DVec2::new(s.min.0, s.min.1) + *d, DVec2::new(s.max.0, s.max.1) + *d)).collect()
    }

    /// The first body (its name) that `p` lies more than `tol` inside, the bodies displaced by
    /// `shift` (from [`Self::displacements`]).
    pub fn inside(&self, p: DVec2, shift: &[DVec2], tol: f64) -> Option<&str> {
        self.bodies.iter().zip(&self.shapes).zip(shift).find_map(|(((name, _), shape), d)| {
            let q = p - *d;
            (shape.depth_inside(q.x, q.y) > tol).then_some(name.as_str())
        })
    }
}

/// Whether `p` lies outside (or on the edge of) every box of `boxes` ([`RigidBodies::boxes`]):
/// then it is inside no body, by any tolerance. A quick test before [`RigidBodies::inside`].
#[inline]
pub fn clear_of_boxes(boxes: &[(DVec2, DVec2)], p: DVec2) -> bool {
    boxes.iter().all(|(lo, hi)| !((p.x > lo.x) & (p.x < hi.x) & (p.y > lo.y) & (p.y < hi.y)))
}

/// Moves every body particle to its place at the end of the step (`t + dt`; the clock
/// advances after this stage) with the body's velocity there.
pub fn prescribed_motion(clock: Res<SimClock>, bodies: Res<RigidBodies>, mut particles: Query<(&BodyMember, &mut Position, &mut Velocity)>) {
    let t = clock.time + clock.dt;
    let now: Vec<(DVec2, DVec2)> =
        (0..bodies.bodies.len()).map(|k| (bodies.kinematics(k).displacement(t), bodies.kinematics(k).velocity(t))).collect();
    for (member, mut x, mut u) in particles.iter_mut() {
        let (d, v) = now[member.body as usize];
        x.0 = member.rest + d;
        u.0 = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_slide() -> LandslideMotion {
        LandslideMotion {
            c1_m_s: 0.86,
            c2_per_s: (0.6f64 / 0.86).atanh() / 0.4,
            accel_time_s: 0.4,
            terminal_m_s: 0.6,
            direction: (-1.0, -1.0),
            stop_drop_m: 0.5,
        }
    }

    #[test]
    fn landslide_displacement_integrates_its_velocity() {
        // Trapezoidal integration of the velocity with 1e-5 s steps matches the closed-form
        // displacement through the acceleration phase, the terminal phase and the stop, to
        // 1e-5 m: the step in which the body stops is integrated as if it moved on for part of
        // it (at most 0.6 m/s x 1e-5 s along each axis); elsewhere the error is 1e-12.
        let m = paper_slide();
        let dt = 1e-5;
        let mut x = DVec2::ZERO;
        let mut t = 0.0;
        while t < 1.5 {
            x += 0.5 * dt * (m.velocity(t) + m.velocity(t + dt));
            t += dt;
            if (x - m.displacement(t)).length() > 1e-5 {
                panic!("t = {t}: integrated {x}, closed form {}", m.displacement(t));
            }
        }
        // The reconstructed c2 makes the speed continuous at 0.4 s and the body stops.
        assert!((m.velocity(0.4 - 1e-9).y + 0.6).abs() < 1e-6);
        assert!((m.velocity(0.4 + 1e-9).y + 0.6).abs() < 1e-12);
        assert_eq!(m.velocity(1.5), DVec2::ZERO);
        assert!((m.displacement(1.5) - DVec2::new(-0.5, -0.5)).length() < 1e-12);
        // Horizontal speed equals the vertical one on a 45 degree slope.
        let v = m.velocity(0.2);
        assert!((v.x - v.y).abs() < 1e-15 && v.y < 0.0);
    }

    #[test]
    fn a_point_is_inside_a_moving_body_where_the_body_is_now() {
        let slide = paper_slide();
        let bodies = RigidBodies {
            bodies: vec![("slide".into(), Motion::Landslide(slide))],
            shapes: vec![ConvexPolygon::new(&[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]).unwrap()],
            external: vec![None],
        };
        let p = DVec2::new(0.1, 0.1);
        assert_eq!(bodies.inside(p, &bodies.displacements(0.0), 0.05), Some("slide"));
        // The slide drops 0.133 m while it accelerates (to 0.4 s) and the remaining 0.367 m at
        // 0.6 m/s, so it stops 0.5 m down and to the left at 1.01 s: at 1.1 s p is outside it.
        let d = bodies.displacements(1.1);
        assert!((d[0] - DVec2::new(-0.5, -0.5)).length() < 1e-12, "{}", d[0]);
        assert_eq!(bodies.inside(p, &d, 0.05), None);
        assert_eq!(bodies.inside(p + DVec2::new(-0.5, -0.5), &d, 0.05), Some("slide"));
    }
}
