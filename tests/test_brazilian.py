"""The Brazilian disc (scenarios/brazilian.py, docs/brazilian.md): the elastic state against Hondros's and the
tensile strength against the 3D Hoek-Brown criterion's centre strength."""

from __future__ import annotations

import pytest

from gpdwarp.core.material import Material
from gpdwarp.parts.brazilian import hondros_centre
from gpdwarp.run.runner import Run
from gpdwarp.scenarios.brazilian import Brazilian


def test_hondros_for_a_point_load_is_the_classic_two_p_over_pi_d_t():
    """Hondros's centre stresses tend to the point load's sigma_x = 2 P / (pi D t) (tension) and sigma_y =
    -6 P / (pi D t) as the contact width goes to zero (Jaeger, Cook & Zimmerman 2007, eq. 10.7.4): to 1e-4 at a
    width of 1e-4 D (the first correction is O((w / D)^2))."""
    tension, compression = hondros_centre(1.0, 1.0e-4 * 0.05, 0.05)
    assert tension == pytest.approx(1.0, rel=1e-4)
    assert compression == pytest.approx(3.0, rel=1e-4)


def test_the_run_goes_on_past_the_split_for_the_same_wave_transits_at_every_size():
    """settle_time's default is 20 us per 50 mm of diameter (a disc's P-wave transit time is proportional to D), so
    a 400 mm disc runs on 160 us past its split; a value given is kept. Exact: a product of two given numbers."""
    assert Brazilian({}).settle_time == pytest.approx(20.0e-6, rel=1e-12)
    assert Brazilian({"diameter": 0.4, "thickness": 0.2, "dx": 0.02}).settle_time == pytest.approx(160.0e-6, rel=1e-12)
    assert Brazilian({"diameter": 0.4, "thickness": 0.2, "dx": 0.02, "settle_time": 5.0e-6}).settle_time == 5.0e-6


def test_brazilian_at_its_defaults():
    """The scene at its defaults (D 50 mm, t 25 mm, dx 2.5 mm, flat platens at 0.3 m/s, omega 20, the default
    law). Measured: the contact width at half the peak 15 mm (0.3 D: the lattice's flat facet, wider than the
    ISRM's), the elastic centre stresses +2.0% / +0.9% of Hondros's for that width (asked within 5%, the
    issue's figure: the disc is a 3D lattice of dx = D / 20, its centre stress a 27-particle average),
    sigma_t = 2 P / (pi D t) 0.84 of the criterion's centre strength (asked within 20%: the Weibull draw fails
    the weakest centre particles first: the weakest of n draws is n^(-1/omega) of the scale, 0.79 for the order
    of 100 particles near the peak tension at omega 20), the first failures near the loaded diameter (100%; asked 80%) and the ledger within 1%."""
    s = Run(Brazilian(), None, quiet=True).execute()
    print({k: s[k] for k in ("contact_width", "hondros_across_error", "hondros_along_error", "tensile_strength",
                             "centre_strength", "tensile_strength_over_centre_strength",
                             "first_failures_near_diameter", "first_failures_tensile", "fragments")})
    assert abs(s["hondros_across_error"]) < 0.05
    assert abs(s["hondros_along_error"]) < 0.05
    assert s["tensile_strength_over_centre_strength"] == pytest.approx(1.0, abs=0.20)
    assert s["first_failures_near_diameter"] >= 0.8
    assert max(abs(s["energy_balance_error_max"]), abs(s["energy_balance_error_min"])) < 0.01


def test_under_the_strength_mode_rule_the_nominal_strength_falls_to_the_criterion_s_with_size():
    """mode_rule = strength (the disc's failures tensile, their crack band taking the fracture energy): a
    cohesive crack's size effect (Bazant's type 1, failure at crack initiation from a smooth surface;
    Rocco et al. 1999 for the splitting test): a disc small against the rock's characteristic length E G_I /
    sigma_t^2 (48 mm) fails above the strength criterion's load, a large one at it. Discs at D / dx = 20 and
    t = D / 2: at D 400 mm (8.4 l_ch; dx 20 mm) sigma_t is within 10% of the criterion's centre strength
    (measured 1.00: what is left of the size effect there, D_b / D = 7% of the fitted type 1 law, docs/
    brazilian.md, and the one Weibull draw's scatter), and the 50 mm disc's is at least 1.2 times the 400 mm
    disc's (measured 1.48 / 1.00; the fitted law gives 1.49); the 50 mm disc's first failures tensile (100%: under
    Griffith's rule alone 62.5%, test above)."""
    large = Run(Brazilian({"diameter": 0.4, "thickness": 0.2, "dx": 0.02, "time_cap": 8.0e-3, "mode_rule": "strength"}),
                None, quiet=True).execute()
    small = Run(Brazilian({"mode_rule": "strength"}), None, quiet=True).execute()
    ratio = small["tensile_strength"] / large["tensile_strength"]
    print(f"sigma_t over the centre strength: D 400 mm {large['tensile_strength_over_centre_strength']:.3f}, "
          f"D 50 mm {small['tensile_strength_over_centre_strength']:.3f}; 50 mm over 400 mm {ratio:.3f}")
    assert large["tensile_strength_over_centre_strength"] == pytest.approx(1.0, abs=0.10)
    assert ratio >= 1.2 and small["first_failures_tensile"] >= 0.8


def test_jaws_press_the_discs_outline_through_a_cushion_as_a_winkler_layer_does(device):
    """contact = outline with a cushion: a rigid disc (every particle shifted by delta towards the top jaw) is
    pushed back with the cushion's k = E_c / t_c times its overlap, summed over the circle: F = t int k g(theta)
    n_y R dtheta, g the overlap of the disc's circle with the jaw's (integrated here on 2e5 points). The surface
    particles stand each for its arc at one contact point (a midpoint rule over a contact of 2a = 4.4 dx at dx 2.5 mm):
    measured +2.1% at dx 2.5 mm and +1.2% at 1.25 mm (first order in dx); asked within 3% and 2%."""
    import numpy as np

    from gpdwarp.core.material import Material
    from gpdwarp.kernels import contact as contact_kernels
    from gpdwarp.parts.brazilian import JAW_RADIUS_RATIO, disc_between_platens

    D, t, k, delta = 0.05, 0.01, 4.0e11, 2.0e-4
    R, Rj = 0.5 * D, JAW_RADIUS_RATIO * 0.5 * D
    theta = np.linspace(-0.5, 0.5, 200001)
    p = np.column_stack([R * np.sin(theta), R * np.cos(theta) + delta]) - np.array([0.0, R - Rj])
    d = np.hypot(p[:, 0], p[:, 1])
    exact = t * np.trapezoid(k * np.maximum(d - Rj, 0.0) * p[:, 1] / d * R, theta)  # the push down on the disc
    for dx, tolerance in ((2.5e-3, 0.03), (1.25e-3, 0.02)):
        builder, _, _ = disc_between_platens(D, t, dx, 0.3, 0.0, jaws=True, material=Material(), outline=True,
                                             cushion=k)
        model = builder.finalize(device)
        state = model.state()
        state.particle_displacement.assign(np.tile(np.array([0.0, delta, 0.0], np.float32), (model.particle_count, 1)))
        contact_kernels.launch_cylinder_contact(model, state, 0.0, 0.0)
        pushed = -state.cylinder_force.numpy().astype(np.float64)[:, 0, 1].sum()
        assert pushed == pytest.approx(exact, rel=tolerance)
        assert np.all(state.cylinder_force.numpy()[:, 1] == 0.0)  # the bottom jaw is clear of the shifted disc


@pytest.mark.parametrize("settings, named", [({"contact": "outline"}, "contact"),
                                             ({"loading": "jaws", "cushion_modulus": 1e9}, "cushion_modulus")])
def test_a_cushion_or_an_outline_contact_where_it_does_not_apply_is_refused(settings, named):
    """The outline and the cushion apply to the jaws; a cushion needs both its modulus and its thickness."""
    with pytest.raises(ValueError, match=named):
        Brazilian(settings)


def centre_stresses(faces: str, thickness: float) -> dict:
    """The elastic disc (dx 2.5 mm, D 50 mm, flat platens) at 150 us: the centre's stresses across, along and
    through [Pa], tension positive."""
    run = Run(Brazilian({"damage_law": "none", "faces": faces, "thickness": thickness, "time_cap": 150.0e-6}), None,
              quiet=True)
    run.execute()
    last = run.history[-1]
    return {"across": last["centre_stress_across"], "along": -last["centre_compressive_stress_along"],
            "through": last["centre_stress_through"]}


def test_held_faces_make_a_slice_the_plane_strain_middle_of_a_thick_disc():
    """faces = held: fixed free-slip planes on a slice's two faces stand for the rock beside it in a thick disc, so
    the centre is in plane strain, sigma_z = nu (sigma_x + sigma_y) (about -3.5 MPa here), where a free slice's
    faces leave it in plane stress, sigma_z = 0. Measured on 8 layers (t 20 mm): 0.91 of the plane-strain value
    (0.81 on 4 layers); free, 4 layers: -1e-3 of it. Asked: 0.85 to 1.02 held, the shortfall being the planes'
    penalty compliance (dx / (10 H) each, 2.5% of the slice's at 8 layers) and the faces' truncated kernels, both
    shrinking as 1 / layers; below 0.05 free (a mid-thickness average of a slice whose faces carry nothing)."""
    nu = Material().poisson_ratio
    held = centre_stresses("held", 0.02)
    free = centre_stresses("free", 0.01)
    ratio_held = held["through"] / (nu * (held["across"] + held["along"]))
    ratio_free = free["through"] / (nu * (free["across"] + free["along"]))
    print(f"sigma_z over nu (sigma_x + sigma_y): held {ratio_held:.3f}, free {ratio_free:.4f}")
    assert 0.85 <= ratio_held <= 1.02
    assert abs(ratio_free) < 0.05
