//! Particle state as a structure of arrays (one `Vec` per field, f64).

use nalgebra::{Matrix3, Vector3};

use crate::material::Branch;

/// All particles of a simulation. Index `i` in every array is the same particle; the order
/// changes when particles are re-sorted by cell, `id` keeps the index at creation.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    /// Position x [m].
    pub position: Vec<Vector3<f64>>,
    /// Velocity v [m/s].
    pub velocity: Vec<Vector3<f64>>,
    /// Mass m [kg], fixed at creation (initial density × lattice cell volume).
    pub mass: Vec<f64>,
    /// Density ρ [kg/m³], integrated by the continuity equation.
    pub density: Vec<f64>,
    /// Deviatoric stress S (symmetric, trace free) [Pa].
    pub deviatoric_stress: Vec<Matrix3<f64>>,
    /// ρ′₀: density at which the particle would be stress free (porosity history).
    pub reference_density: Vec<f64>,
    /// Pressure from the last equation-of-state evaluation [Pa].
    pub pressure: Vec<f64>,
    /// Sound speed from the last equation-of-state evaluation [m/s].
    pub sound_speed: Vec<f64>,
    /// Equation-of-state branch of the last evaluation.
    pub branch: Vec<Branch>,
    /// Last von Mises scaling factor f ≤ 1 (1 = elastic in shear).
    pub yield_factor: Vec<f64>,
    /// The particle lies where both bodies' material has flowed together
    /// (`numerics.body_interface = merging`; a history flag, never reset; false otherwise).
    pub merged: Vec<bool>,
    /// Parent body index.
    pub body: Vec<u32>,
    /// Index at creation.
    pub id: Vec<u32>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there is no particle.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Add one unstressed particle at its initial density.
    pub fn push(&mut self, position: Vector3<f64>, velocity: Vector3<f64>, mass: f64, density: f64, body: u32) {
        let id = self.len() as u32;
        self.position.push(position);
        self.velocity.push(velocity);
        self.mass.push(mass);
        self.density.push(density);
        self.deviatoric_stress.push(Matrix3::zeros());
        self.reference_density.push(density);
        self.pressure.push(0.0);
        self.sound_speed.push(0.0);
        self.branch.push(Branch::Elastic);
        self.yield_factor.push(1.0);
        self.merged.push(false);
        self.body.push(body);
        self.id.push(id);
    }

    /// Reorder every array so that new index k holds old particle `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            let old = std::mem::take(v);
            *v = order.iter().map(|&k| old[k as usize]).collect();
        }
        apply(&mut self.position, order);
        apply(&mut self.velocity, order);
        apply(&mut self.mass, order);
        apply(&mut self.density, order);
        apply(&mut self.deviatoric_stress, order);
        apply(&mut self.reference_density, order);
        apply(&mut self.pressure, order);
        apply(&mut self.sound_speed, order);
        apply(&mut self.branch, order);
        apply(&mut self.yield_factor, order);
        apply(&mut self.merged, order);
        apply(&mut self.body, order);
        apply(&mut self.id, order);
    }
}
