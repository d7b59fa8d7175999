#!/usr/bin/env python3
"""accrete's peer benchmark: the elastic two-sphere collision of
`elastic-4000.toml`, computed by PySPH 1.0b2 for a side-by-side timing.

The work: two equal elastic spheres (R = 1 m, rho0 = 100 kg/m^3, K = 6e5 Pa,
mu = 3e5 Pa) meet head-on at 10 m/s. Particles sit on an fcc lattice whose
nearest-neighbour spacing d is chosen as accrete chooses it for
`resolution.particles` (about N per sphere), with h = 1.158 d and a gap of
one spacing between the surfaces, as in accrete's collision setup.

The equations are PySPH's standard ones for elastic solids (those its
ElasticSolidsScheme assembles), written out here so that the velocity
gradient is the 3-D one (the 1.0b2 scheme always adds the 2-D gradient):
isothermal EOS, velocity gradient, Monaghan's artificial stress; continuity,
momentum with stress, Monaghan viscosity (alpha = beta = 1), Hooke's law with
the Jaumann rate, and dx/dt = v (no XSPH). Both spheres are one particle
array, so they interact through the ordinary SPH sums. Time integration:
PySPH's EPEC predictor-corrector (two force evaluations per step) with a
fixed step 0.25 h / c_L, c_L the longitudinal wave speed.

The loop alone is timed (from the first step's start to the last step's end),
so the one-off compilation of PySPH's generated code is left out; run once
with few particles to compile before timing.
"""
import argparse
import json
import math
import platform
import sys
import time

import numpy as np

RADIUS = 1.0
DENSITY = 100.0
BULK_MODULUS = 6e5
SHEAR_MODULUS = 3e5
RELATIVE_SPEED = 10.0
SMOOTHING_FACTOR = 1.158  # h / d, as in elastic-4000.toml
GAP_SPACINGS = 1.0


def fcc_ball(spacing):
    """fcc sites (nearest-neighbour distance `spacing`) with |r| <= RADIUS."""
    a = spacing * math.sqrt(2.0)  # cubic lattice constant
    n = int(RADIUS / a) + 2
    cells = np.arange(-n, n + 1, dtype=float)
    corners = np.stack(np.meshgrid(cells, cells, cells, indexing="ij"), axis=-1).reshape(-1, 3)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    sites = (corners[:, None, :] + basis[None, :, :]).reshape(-1, 3) * a
    return sites[np.einsum("ij,ij->i", sites, sites) <= RADIUS * RADIUS]


def spacing_for(particles):
    """Start from N = sqrt(2) V / d^3 and correct for the surface, as accrete does."""
    volume = 4.0 / 3.0 * math.pi * RADIUS ** 3
    d = (math.sqrt(2.0) * volume / particles) ** (1.0 / 3.0)
    for _ in range(4):
        d *= (max(len(fcc_ball(d)), 1) / particles) ** (1.0 / 3.0)
    return d


def longitudinal_speed():
    return math.sqrt((BULK_MODULUS + 4.0 * SHEAR_MODULUS / 3.0) / DENSITY)


def build_particles(spacing):
    from pysph.sph.solid_mech.basic import get_particle_array_elastic_dynamics

    ball = fcc_ball(spacing)
    offset = RADIUS + 0.5 * GAP_SPACINGS * spacing
    left, right = ball - [offset, 0, 0], ball + [offset, 0, 0]
    x, y, z = np.concatenate([left, right]).T
    u = np.concatenate([np.full(len(ball), 0.5 * RELATIVE_SPEED), np.full(len(ball), -0.5 * RELATIVE_SPEED)])
    h = SMOOTHING_FACTOR * spacing
    mass = DENSITY * spacing ** 3 / math.sqrt(2.0)  # fcc: d^3 / sqrt(2) per site
    # PySPH wants Young's modulus and Poisson's ratio; these give K and mu exactly.
    young = 9.0 * BULK_MODULUS * SHEAR_MODULUS / (3.0 * BULK_MODULUS + SHEAR_MODULUS)
    poisson = (3.0 * BULK_MODULUS - 2.0 * SHEAR_MODULUS) / (2.0 * (3.0 * BULK_MODULUS + SHEAR_MODULUS))
    pa = get_particle_array_elastic_dynamics(
        name="solid", x=x, y=y, z=z, u=u, h=h, m=mass, rho=DENSITY,
        constants=dict(E=young, nu=poisson, rho_ref=DENSITY),
    )
    # Monaghan's artificial stress needs W(d) for its normalisation.
    from pysph.base.kernels import CubicSpline
    pa.wdeltap[0] = CubicSpline(dim=3).kernel(rij=spacing, h=h)
    return pa, len(ball)


def equations():
    from pysph.sph.basic_equations import ContinuityEquation, MonaghanArtificialViscosity, VelocityGradient3D
    from pysph.sph.equation import Equation, Group
    from pysph.sph.solid_mech.basic import (HookesDeviatoricStressRate, IsothermalEOS, MomentumEquationWithStress,
                                            MonaghanArtificialStress)

    class PositionRate(Equation):
        """dx/dt = v without a neighbour loop (what XSPH gives with eps = 0)."""

        def loop(self, d_idx, d_ax, d_ay, d_az, d_u, d_v, d_w):
            d_ax[d_idx] = d_u[d_idx]
            d_ay[d_idx] = d_v[d_idx]
            d_az[d_idx] = d_w[d_idx]

    solid = ["solid"]
    return [
        Group(equations=[
            IsothermalEOS(dest="solid", sources=None),
            VelocityGradient3D(dest="solid", sources=solid),
            MonaghanArtificialStress(dest="solid", sources=None, eps=0.3),
        ]),
        Group(equations=[
            ContinuityEquation(dest="solid", sources=solid),
            MomentumEquationWithStress(dest="solid", sources=solid),
            MonaghanArtificialViscosity(dest="solid", sources=solid, alpha=1.0, beta=1.0),
            HookesDeviatoricStressRate(dest="solid", sources=None),
            PositionRate(dest="solid", sources=None),
        ]),
    ]


def kinetic_energy(pa):
    return 0.5 * float(np.sum(pa.m * (pa.u ** 2 + pa.v ** 2 + pa.w ** 2)))


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--particles", type=int, default=4000, help="particles per sphere (about)")
    parser.add_argument("--steps", type=int, default=200, help="fixed steps to take")
    parser.add_argument("--openmp", action="store_true", help="PySPH's OpenMP backend (threads: OMP_NUM_THREADS)")
    parser.add_argument("--summary", help="write the measurements to this JSON file")
    parser.add_argument("--out", default="pysph-two-spheres", help="PySPH's output folder")
    args = parser.parse_args(argv)

    from pysph.base.kernels import CubicSpline
    from pysph.solver.application import Application
    from pysph.sph.integrator import EPECIntegrator
    from pysph.sph.integrator_step import SolidMechStep
    from pysph.solver.solver import Solver

    spacing = spacing_for(args.particles)
    h = SMOOTHING_FACTOR * spacing
    dt = 0.25 * h / longitudinal_speed()
    clock = {}

    class TwoSpheres(Application):
        def create_particles(self):
            pa, self.per_sphere = build_particles(spacing)
            self.initial_energy = kinetic_energy(pa)
            return [pa]

        def create_equations(self):
            return equations()

        def create_solver(self):
            integrator = EPECIntegrator(solid=SolidMechStep())
            # Output only at the end: the timing is of the SPH loop, not of file writing.
            return Solver(kernel=CubicSpline(dim=3), dim=3, integrator=integrator, dt=dt,
                          tf=dt * args.steps, pfreq=10 * args.steps)

        def pre_step(self, solver):
            clock.setdefault("start", time.perf_counter())

        def post_step(self, solver):
            clock["end"] = time.perf_counter()

    pysph_args = ["-d", args.out, "--disable-output"] + (["--openmp"] if args.openmp else [])
    app = TwoSpheres(fname="two_spheres")
    app.run(pysph_args)
    pa = app.particles[0]
    steps = app.solver.count
    wall = clock["end"] - clock["start"]
    finite = bool(np.all(np.isfinite(pa.x)) and np.all(np.isfinite(pa.u)))
    summary = {
        "particles": int(pa.get_number_of_particles()),
        "particles_per_sphere": int(app.per_sphere),
        "steps": int(steps),
        "dt": dt,
        "spacing": spacing,
        "smoothing_length": h,
        "simulated_time": dt * steps,
        "loop_wall_seconds": wall,
        "particle_steps_per_second": pa.get_number_of_particles() * steps / wall,
        "kinetic_energy_ratio": kinetic_energy(pa) / app.initial_energy,
        "finite": finite,
        "openmp": args.openmp,
        "python": platform.python_version(),
    }
    try:
        import pysph
        summary["pysph"] = pysph.__version__
    except (ImportError, AttributeError):
        pass
    text = json.dumps(summary, indent=2)
    print(text)
    if args.summary:
        with open(args.summary, "w") as f:
            f.write(text + "\n")
    return 0 if finite else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
