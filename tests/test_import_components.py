"""OpenRocket import: each component kind of the hand-written designs in tests/data/openrocket,
weighed against closed-form volumes (OpenRocket's rules: bulk density x volume, surface
density x area, line density x length) and placed by OpenRocket's axial methods."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from srtfs.formats.openrocket import place, read_ork, stage_mass, walk
from srtfs.formats.openrocket.mass import own_body

DATA = pathlib.Path(__file__).resolve().parent / "data" / "openrocket"
R, T_TUBE, RHO = 0.025, 0.001, 1000.0  # body tube of every test design: radius, wall, density


def structure(name: str):
    design = read_ork(DATA / name)
    return stage_mass(place(design)[0])


def added(name: str, base: str = "base.ork") -> tuple[float, float]:
    """(mass, CG) of what a design adds to another (the difference of their structures)."""
    a, b = structure(name), structure(base)
    mass = a.mass_kg - b.mass_kg
    return mass, (a.mass_kg * a.cg_m - b.mass_kg * b.cg_m) / mass


def ring_kg(outer: float, inner: float, length: float, density: float) -> float:
    return math.pi * (outer**2 - inner**2) * length * density


def test_base_design_components():
    tree = place(read_ork(DATA / "base.ork"))[0]
    bodies = {n.part.name: own_body(n) for n in walk(tree) if own_body(n) is not None}
    # Conical shell of normal thickness t: the inner cone is offset by t / cos(phi).
    length, t = 0.2, 0.002
    t_r = t * math.hypot(length, R) / length
    x0 = t_r * length / R
    outer_v, inner_v = R**2 * length, (R - t_r) ** 2 * (length - x0)
    nose_kg = math.pi / 3 * (outer_v - inner_v) * RHO
    nose_cg = (outer_v * 0.75 * length - inner_v * (x0 + 0.75 * (length - x0))) / (outer_v - inner_v)
    np.testing.assert_allclose(bodies["Nose"].mass_kg, nose_kg, rtol=2e-3)
    np.testing.assert_allclose(bodies["Nose"].x_m, nose_cg, rtol=2e-3)
    np.testing.assert_allclose(bodies["Body"].mass_kg, ring_kg(R, R - T_TUBE, 0.8, RHO), rtol=1e-12)
    np.testing.assert_allclose(bodies["Body"].x_m, 0.6, rtol=1e-12)
    # Trapezoid (root 0.1, tip 0.05, sweep 0.05, span 0.06): a triangle and a rectangle.
    area = 0.5 * 0.05 * 0.06 + 0.05 * 0.06
    centroid = (0.5 * 0.05 * 0.06 * 0.1 / 3 + 0.05 * 0.06 * 0.075) / area
    np.testing.assert_allclose(bodies["Fins"].mass_kg, 3 * area * 0.003 * 500.0, rtol=1e-12)
    np.testing.assert_allclose(bodies["Fins"].x_m, 0.9 + centroid, rtol=1e-12)
    np.testing.assert_allclose(bodies["Motor mount"].mass_kg, ring_kg(0.0155, 0.015, 0.15, RHO))
    np.testing.assert_allclose(bodies["Motor mount"].x_m, 0.925)


def test_filled_conical_boattail():
    r1, r2, length = 0.025, 0.018, 0.05
    mass, cg = added("transition.ork")
    np.testing.assert_allclose(mass, math.pi * length / 3 * (r1**2 + r1 * r2 + r2**2) * RHO, rtol=1e-9)
    frustum_cg = length * (r1**2 + 2 * r1 * r2 + 3 * r2**2) / (4 * (r1**2 + r1 * r2 + r2**2))
    np.testing.assert_allclose(cg, 1.0 + frustum_cg, rtol=1e-9)


def test_nose_shoulder_and_cap():
    tree = place(read_ork(DATA / "nose_shoulder.ork"))[0]
    nose = next(n for n in walk(tree) if n.kind == "nosecone")
    with_shoulder = own_body(nose)
    nose.part.element.find("aftshoulderlength").text = "0.0"
    bare = own_body(nose)
    ring = ring_kg(0.024, 0.022, 0.04, RHO)
    cap = ring_kg(0.022, 0.0, 0.002, RHO)
    np.testing.assert_allclose(with_shoulder.mass_kg - bare.mass_kg, ring + cap, rtol=1e-9)
    moment = with_shoulder.mass_kg * with_shoulder.x_m - bare.mass_kg * bare.x_m
    np.testing.assert_allclose(moment, ring * 0.22 + cap * 0.239, rtol=1e-9)


def test_elliptical_and_freeform_fins():
    trapezoid = 3 * 0.0045 * 0.003 * 500.0
    mass, _ = added("elliptical_fins.ork")
    ellipse = 4 * math.pi / 4 * 0.1 * 0.06 * 0.003 * 0.99 * 500.0  # rounded: 0.99 of the volume
    np.testing.assert_allclose(mass + trapezoid, ellipse, rtol=3e-3)  # 31-point outline
    design = read_ork(DATA / "freeform_fins.ork")
    fins = next(n for n in walk(place(design)[0]) if n.kind == "freeformfinset")
    body = own_body(fins)
    np.testing.assert_allclose(body.mass_kg, 3 * 0.5 * 0.09 * 0.06 * 0.003 * 0.85 * 500.0, rtol=1e-12)
    np.testing.assert_allclose(body.x_m, 0.91 + 0.06, rtol=1e-12)  # bottom-aligned, centroid 2/3


def test_launch_lug_and_rail_buttons():
    mass, cg = added("launch_lug.ork")
    np.testing.assert_allclose(mass, ring_kg(0.0035, 0.003, 0.05, 680.0), rtol=1e-9)
    np.testing.assert_allclose(cg, 0.6, rtol=1e-9)  # middle of the body
    mass, cg = added("rail_buttons.ork")
    od, idia, base, flange, height = 0.0097, 0.008, 0.002, 0.002, 0.0097
    one = math.pi * ((od / 2) ** 2 * (base + flange) + (idia / 2) ** 2 * (height - base - flange))
    np.testing.assert_allclose(mass, 2 * one * 1420.0, rtol=1e-9)
    np.testing.assert_allclose(cg, 0.4 + 0.2, rtol=1e-9)  # two buttons 0.4 m apart from 0.4 m


def test_rings_take_their_radii_from_parent_and_inner_tube():
    design = read_ork(DATA / "rings.ork")
    bodies = {n.part.name: own_body(n) for n in walk(place(design)[0])}
    expected = {
        "Ring": (ring_kg(0.024, 0.0155, 0.005, 600.0), 0.8975),  # body inside / mount outside
        "Bulkhead": (ring_kg(0.024, 0.0, 0.004, 600.0), 0.502),
        "Coupler": (ring_kg(0.024, 0.023, 0.1, RHO), 0.35),
        "Block": (ring_kg(0.015, 0.012, 0.005, 600.0), 0.8525),  # inside the motor mount
    }
    for name, (mass, cg) in expected.items():
        np.testing.assert_allclose(bodies[name].mass_kg, mass, rtol=1e-9, err_msg=name)
        np.testing.assert_allclose(bodies[name].x_m, cg, rtol=1e-9, err_msg=name)


def test_mass_component_shock_cord_parachute_streamer():
    mass, cg = added("mass_objects.ork")
    np.testing.assert_allclose(mass, 0.05 + 2.0 * 0.002, rtol=1e-9)
    np.testing.assert_allclose(cg, (0.05 * 0.33 + 0.004 * 0.245) / 0.054, rtol=1e-9)
    main = math.pi * 0.4**2 * 0.05 + 8 * 0.8 * 0.001
    drogue = math.pi * 0.15**2 * 0.05 + 4 * 0.3 * 0.001
    mass, cg = added("parachute.ork")
    np.testing.assert_allclose(mass, main + drogue, rtol=1e-9)
    np.testing.assert_allclose(cg, (main * 0.29 + drogue * 0.365) / (main + drogue), rtol=1e-9)
    mass, cg = added("streamer.ork")
    np.testing.assert_allclose([mass, cg], [1.0 * 0.1 * 0.1, 0.275], rtol=1e-9)


def test_overrides():
    base = structure("base.ork")
    tube = ring_kg(R, R - T_TUBE, 0.8, RHO)
    got = structure("overrides.ork")
    # The tube's own mass is replaced (its children stay); the ballast's CG moves to 0.3 + 0.05.
    mass = base.mass_kg - tube + 0.2 + 0.1
    moment = base.mass_kg * base.cg_m - tube * 0.6 + 0.2 * 0.6 + 0.1 * 0.35
    np.testing.assert_allclose([got.mass_kg, got.cg_m], [mass, moment / mass], rtol=1e-9)
    # A stage overridden with its subcomponents: the whole stage weighs 1.5 kg at its CG.
    got = structure("stage_override.ork")
    np.testing.assert_allclose([got.mass_kg, got.cg_m], [1.5, base.cg_m], rtol=1e-9)
    # Its pitch inertia is OpenRocket's (MassCalculation): the 1.5 kg is a point at the
    # children's CG, the children keep their own inertias at their own masses (not scaled to it).
    np.testing.assert_allclose(got.pitch_inertia_kgm2, base.pitch_inertia_kgm2, rtol=1e-9)


def test_per_stage_mass_of_a_two_stage_design():
    stages = [stage_mass(tree) for tree in place(read_ork(DATA / "two_stage.ork"))]
    assert len(stages) == 2
    np.testing.assert_allclose(stages[1].mass_kg, ring_kg(R, R - T_TUBE, 0.3, RHO), rtol=1e-12)
    np.testing.assert_allclose(stages[1].cg_m, 1.15, rtol=1e-12)  # below the 1 m sustainer
    np.testing.assert_allclose(stages[0].mass_kg, structure("base.ork").mass_kg, rtol=1e-12)
    assert stages[1].pitch_inertia_kgm2 > 0


def test_pitch_inertia_of_a_tube_about_its_cg():
    tree = place(read_ork(DATA / "base.ork"))[0]
    body = next(n for n in walk(tree) if n.part.name == "Body")
    m = ring_kg(R, R - T_TUBE, 0.8, RHO)
    np.testing.assert_allclose(own_body(body).inertia_kgm2,
                               m * (3 * (R**2 + (R - T_TUBE) ** 2) + 0.8**2) / 12, rtol=1e-12)


@pytest.mark.parametrize("name", sorted(p.name for p in DATA.glob("*.ork")))
def test_every_test_design_reads(name):
    if name == "not_openrocket.ork":
        pytest.skip("the non-OpenRocket file is tested for its error")
    design = read_ork(DATA / name)
    assert design.stages and design.name


def test_auto_radius_is_resolved_from_the_neighbours():
    """A saved 'auto' value may be stale: OpenRocket resolves it again from the next fixed
    radius (the nose's 0.025 m here), and so does the importer."""
    design = read_ork(DATA / "base.ork")
    tube = next(p for p in design.stages[0].children if p.kind == "bodytube")
    tube.element.find("radius").text = "auto 0.02"
    body = next(n for n in walk(place(design)[0]) if n.part.name == "Body")
    np.testing.assert_allclose(own_body(body).mass_kg, ring_kg(R, R - T_TUBE, 0.8, RHO), rtol=1e-12)


def test_openrocket_15_style_file():
    """<position> for <axialoffset>, a plain 'auto' radius, the single 'override
    subcomponents' flag (the tube's 0.5 kg stands for it and everything inside), a motor
    configuration without stage entries and a fin tab placed from the fin's front."""
    design = read_ork(DATA / "openrocket_15_style.ork")
    tree = place(design)[0]
    nose = own_body(next(n for n in walk(tree) if n.kind == "nosecone"))
    got = stage_mass(tree)
    np.testing.assert_allclose(got.mass_kg, nose.mass_kg + 0.5, rtol=1e-12)
    np.testing.assert_allclose(got.cg_m, (nose.mass_kg * nose.x_m + 0.5 * 0.6) / got.mass_kg,
                               rtol=1e-12)
    fins = own_body(next(n for n in walk(tree) if n.kind == "trapezoidfinset"))
    panel, tab = 3 * 0.0045 * 0.003 * 500.0, 3 * 0.01 * 0.04 * 0.003 * 500.0
    panel_x = 0.9 + (0.5 * 0.05 * 0.06 * 0.1 / 3 + 0.05 * 0.06 * 0.075) / 0.0045
    np.testing.assert_allclose(fins.mass_kg, panel + tab, rtol=1e-12)
    np.testing.assert_allclose(fins.x_m, (panel * panel_x + tab * (0.9 + 0.03 + 0.02)) / (panel + tab),
                               rtol=1e-12)
