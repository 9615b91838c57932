"""Every output a run writes, declared once: each VTK frame field, each crack-file field, each history.csv
column, each summary.json key and each `stopped` reason, with its unit, sign and meaning.

The writers read the units from here (each frame file names its fields' units in a comment, FrameRecorder:
VTK's string field data is not one meshio can read back), the energy plot reads the ledger's terms from here
(LEDGER, written into config.json), docs/outputs.md is made from here (`python -m gpdwarp.core.outputs > docs/outputs.md`), and tests/test_outputs.py fails when a run
writes a name that has no entry, or when docs/outputs.md is not what this module makes.

Units are SI; "-" is a dimensionless ratio, "" a count, a label or a flag. Stress is tension-positive
unless the entry says compression-positive (README, "Units and sign convention").
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Output:
    unit: str
    meaning: str


# frames/frame_NNNNNN.vtu: one vertex per particle at its current position [m]
FRAME_FIELDS: dict[str, Output] = {
    # every frame (gpdwarp/run/recorders.py point_data)
    "particle_id": Output("", "Particle index, the same in every frame (reference position = point - displacement)."),
    "displacement": Output("m", "Displacement u = x - X from the reference position, 3 components."),
    "velocity": Output("m/s", "Particle velocity, 3 components."),
    "stress": Output("Pa", "Cauchy stress, tension-positive, 9 components row-major (xx, xy, xz, yx, ..., zz); zero "
                     "for a particle the law has released (particle law, the fault law's open cracks)."),
    "von_mises": Output("Pa", "Von Mises equivalent stress sqrt(3/2 s:s), s the deviatoric part of `stress`."),
    "principal_stress": Output("Pa", "The three eigenvalues of `stress`, descending (the first the most tensile), "
                               "tension-positive."),
    # damage, every law (the law's damage_field; none and ucs-elastic: all 0)
    "damage": Output("-", "The damage law's damage field, 0..1 per particle (DamageLaw.damage_field): fault law the "
                     "crack damage d of the first crack; phase field its d; particle law 1 where failed, else 0; "
                     "none and ucs-elastic 0."),
    "damage_mode": Output("", "The particle's failure code: 0 intact, 1 failed in tension, 2 failed in shear "
                          "(State.particle_damage; the mode of its first failure, fixed at its onset)."),
    "damage_time": Output("s", "Simulated time at which the particle failed (its crack's or damage's onset), -1 while "
                          "intact."),
    "sigma_c": Output("Pa", "The particle's uniaxial compressive strength, the sigma_c of its Hoek-Brown criterion "
                      "(Weibull-distributed in ucs and nscb, gpdwarp/core/heterogeneity.py; the material's own in "
                      "ucs-elastic)."),
    # fault law only (FaultLaw.frame_fields, gpdwarp/core/laws/fault.py)
    "crack_normal": Output("-", "Fault law: unit normal of the particle's first crack in the reference frame, fixed at "
                           "its onset; zero where intact."),
    "crack_open": Output("", "Fault law: 1 where the first crack is open (no traction across it), 0 where it is closed "
                         "(a frictional fault) or the particle is intact."),
    "crack_slip": Output("-", "Fault law: size of the first crack's slip strain on its plane (the frictional sliding "
                         "kept per particle); 0 where intact."),
    "crack_stage": Output("", "Fault law: 0 one crack (or intact), 1 a second crack on another plane, 2 a granular "
                          "point carrying its pressure only."),
    # fracture scenes (ucs, nscb): Scene.fragment_ids
    "fragment_id": Output("", "Fragment label, 0 for the heaviest fragment (particle law: the largest) and on, -1 for "
                          "debris below the minimum size (and, under the particle law, for failed particles and the "
                          "unbreakable platen or pin layers); gpdwarp/parts/fragments.py. ucs and nscb only."),
}

# frames/cracks_NNNNNN.vtu (laws with crack points, the fault law): one vertex per crack at damage >= 0.5
CRACK_FIELDS: dict[str, Output] = {
    # FaultLaw.crack_points: the cracked particles at crack damage >= 0.5, each at its current position
    "normal": Output("-", "Unit normal of the first crack in the current frame (F^-T n of its reference normal, "
                     "normalised); the renders draw a crack-face disc in the plane it defines."),
    "mode": Output("", "The crack's mode: 1 tensile, 2 shear (the particle's `damage_mode`)."),
    "facet_time": Output("s", "Simulated time of the crack's onset (the particle's `damage_time`)."),
    "damage": Output("-", "The first crack's damage d, 0.5..1 (only cracks from CRACK_POINT_DAMAGE = 0.5 on are "
                     "listed)."),
    "open": Output("", "1 where the crack is open (no traction across it), 0 where it is closed (a frictional "
                   "fault)."),
    "stage": Output("", "0 one crack, 1 a second crack on another plane, 2 a granular point."),
}

# history.csv: one row per record interval (which columns a run has depends on its scene, loading and law)
HISTORY_COLUMNS: dict[str, Output] = {
    # every run (gpdwarp/run/runner.py record)
    "time": Output("s", "Simulated time of the record."),
    "step": Output("", "Time step number of the record (written as a float)."),
    # uniaxial loading (ucs, ucs-elastic; gpdwarp/parts/uniaxial.py UniaxialProbe, SHPBProbe between bars)
    "platen_displacement": Output("m", "Platens: the moving platen's travel towards the fixed one (|v| s(t) under the "
                                  "speed ramp); between bars (ucs, loading = shpb): the two bar ends' travel towards "
                                  "the specimen, summed (its shortening)."),
    "platen_force": Output("N", "Normal force of the moving platen (between bars: of the incident bar's end, the "
                           "2-wave force, = `front_force`) on the specimen, positive pushing (compression-positive)."),
    "support_force": Output("N", "ucs, ucs-elastic: normal force of the fixed platen (between bars: of the transmitted "
                            "bar's end, = `back_force`) on the specimen; nscb: the two pins' force along the load axis "
                            "(between bars the transmitted bar's 1-wave force); positive pushing on the specimen."),
    "compressive_stress": Output("Pa", "Compression-positive axial stress the ucs run reads (its peak, events and "
                                 "stop): platens, `platen_force` / `area` (the moving platen); between bars the "
                                 "1-wave stress `back_force` / `area`, as a lab reads it."),
    "area": Output("m^2", "Cross-section of the prism normal to the load axis (of the lattice: round(size / dx) cells "
                   "of dx), constant."),
    "compressive_strain": Output("-", "Compression-positive nominal strain: `platen_displacement` over the prism's "
                                 "height (the paper's definition, with the platen contact and end-zone compliance); "
                                 "between bars the 3-wave strain, the bar ends' travel over the height."),
    "specimen_compressive_strain": Output("-", "Compression-positive axial strain of a mid-height gauge: the change "
                                          "in mean axial displacement between the particle layers nearest 1/4 and "
                                          "3/4 of the height, over their distance, negated."),
    "specimen_strain_x": Output("-", "Lateral gauge strain along x, tension-positive (expansion positive): the mean "
                                "displacement of the two side faces over the middle half of the height, over their "
                                "distance. A lateral axis: x and z at the default load_axis = y."),
    "specimen_strain_y": Output("-", "As `specimen_strain_x`, along y: written when y is lateral to the load, "
                                "load_axis = x or z."),
    "specimen_strain_z": Output("-", "As `specimen_strain_x`, along z (lateral unless load_axis = z)."),
    # the energy terms (gpdwarp/core/energy.py energies, EnergyLedger), every run
    "kinetic_energy": Output("J", "Kinetic energy of the particles, sum of m v^2 / 2."),
    "strain_energy": Output("J", "Strain energy held by the particles, sum of V psi (State.particle_strain_energy; a "
                            "damaged particle holds only what its law leaves it)."),
    "contact_energy": Output("J", "Penalty energy of the rigid planes (platens, bar ends, the flat nscb head), sum of "
                             "f_n^2 / (2 k) over particles and planes."),
    "particle_contact_energy": Output("J", "Penalty energy of particle-particle contact across broken pairs, sum of "
                                      "k (d_c - r)^2 / 2 over pairs closer than the contact distance and not bonded "
                                      "(EnergyLedger, a k-d tree among the damaged particles and their neighbours, "
                                      "refreshed every 5 records and held between); 0 until the solver's particle "
                                      "contact switches on at the first failure."),
    "cylinder_contact_energy": Output("J", "Penalty energy of the rigid cylinders (nscb's pins, a pin head), sum of "
                                      "|f|^2 / (2 k) per particle and cylinder; 0 without cylinders."),
    "viscous_dissipation": Output("J", "Energy dissipated by the artificial viscosity since the start, cumulative."),
    "hourglass_dissipation": Output("J", "Energy taken out by the hourglass-control forces (minus their work, "
                                    "booked in the kick), cumulative; they store none, and it may have either sign."),
    "damage_dissipation": Output("J", "Strain energy freed by damage since the start, booked per particle on the step "
                                 "path (State.particle_damage_dissipation): the particle law's release, the fault "
                                 "law's softening and releases, the phase field's degradation; 0 under none."),
    "friction_dissipation": Output("J", "Fault law: frictional work on the closed cracks since the start (the slip "
                                   "returns of kernels/fault.py, FaultLaw.ledger_terms)."),
    "external_work": Output("J", "Work done on the particles by the moving rigid bodies (platens, head, pins, bar "
                            "ends) since the start, summed with the end-of-step force (first order in dt)."),
    "reform_energy": Output("J", "Re-forming energy since the start: the jump of the neighbours' strain energy when a "
                            "released particle leaves their correction matrices (or cuts their pairs) at fixed "
                            "displacement; a numerical source, no force did work for it (State.particle_reform_"
                            "energy; particle and fault laws)."),
    "energy_excess": Output("J", "Tracked energy (stored plus dissipated) minus the supplied energy (the initial "
                            "energy plus `external_work`) minus `reform_energy`: the balance's error, positive when "
                            "the scheme created energy."),
    "energy_balance_error": Output("-", "`energy_excess` over the largest supplied energy (initial plus external work) "
                                   "so far; 0 while nothing has been put in (gpdwarp/core/energy.py EnergyLedger)."),
    # the guards' figures (gpdwarp/run/guards.py Guard.check), every run
    "max_speed": Output("m/s", "Largest particle speed in the record (the guard stops the run above the P-wave "
                        "speed)."),
    "max_rigid_overlap": Output("m", "Largest overlap r - distance of a particle (radius r = dx / 2) with a rigid "
                                "plane or cylinder; 0 without contact (the guard stops the run when a centre passes "
                                "through)."),
    # damage and fragments (gpdwarp/parts/fracture.py FractureProbe): ucs and nscb
    "damaged_fraction": Output("-", "Share of the particles that have failed (a non-zero `damage_mode`): fault law, "
                               "with a crack; particle law, released; phase field, past its damage's onset; 0 under "
                               "none."),
    "tensile_fraction": Output("-", "Share of the particles failed in tension (`damage_mode` 1)."),
    "shear_fraction": Output("-", "Share of the particles failed in shear (`damage_mode` 2)."),
    "cracked_fraction": Output("-", "Share of the particles at damage >= 0.5 (the law's `damage` field): what the "
                               "paper's pictures read as crack."),
    "broken_pair_fraction": Output("-", "Share of the neighbour pairs the law counts broken (DamageLaw.pair_state, "
                                   "q >= 1); laws with a bond graph (fault, phase field, none), not the particle "
                                   "law."),
    "fragments": Output("", "Number of fragments (gpdwarp/parts/fragments.py): components over the unbroken pairs of "
                        "at least 10 particles (fault, phase field, none) or of the intact breakable particles of at "
                        "least 1% of them (particle law). ucs recounts every min(5 us, expected peak time / 40) and "
                        "holds the count between; nscb every record."),
    # split Hopkinson bars (gpdwarp/parts/shpb.py bar_signals, BarGauges): ucs and nscb with loading = shpb
    "incident_strain": Output("-", "Incident wave at the incident bar's face, -v_i / c, tension-positive as a gauge "
                              "reads it (a compressive pulse is negative)."),
    "reflected_strain": Output("-", "Reflected wave at the incident bar's face, (v_i - F / Z_i) / c, "
                               "tension-positive."),
    "transmitted_strain": Output("-", "Transmitted wave at the transmitted bar's face, -F_t / (Z_t c_t), "
                                 "tension-positive."),
    "incident_gauge_strain": Output("-", "What the incident bar's gauge reads at this time, `incident_gauge_distance` "
                                    "from the face: the incident wave on its way in plus the reflected wave the face "
                                    "sent that distance / c ago; tension-positive."),
    "transmitted_gauge_strain": Output("-", "What the transmitted bar's gauge reads at this time: the transmitted wave "
                                       "its face sent `transmitted_gauge_distance` / c ago; tension-positive."),
    "front_force": Output("N", "2-wave force: the specimen's force on the incident bar's end (= `platen_force`, "
                          "nscb `head_force`), compression-positive."),
    "back_force": Output("N", "1-wave force: the specimen's force on the transmitted bar's end (= `support_force`), "
                         "compression-positive."),
    "force_ratio": Output("-", "`back_force` / `front_force` (1 in equilibrium); 0 while there is no front force."),
    "incident_end_velocity": Output("m/s", "Speed of the incident bar's end towards the specimen, 2 v_i - F / Z_i."),
    "transmitted_end_velocity": Output("m/s", "Speed of the transmitted bar's end towards the specimen, -F_t / Z_t "
                                       "(negative: it moves away)."),
    "three_wave_stress": Output("Pa", "ucs between bars: the 3-wave stress (front + back) / (2 A), "
                                "compression-positive."),
    "three_wave_strain_rate": Output("1/s", "ucs between bars: the 3-wave strain rate, the two ends' speeds towards "
                                     "the specimen summed over its height, compression-positive."),
    "specimen_mean_axial_stress": Output("Pa", "ucs between bars: the particles' mean axial Cauchy stress, negated "
                                         "(compression-positive although not named compressive_), the specimen's own "
                                         "stress the 3-wave stress is checked against."),
    # bend test (nscb; gpdwarp/parts/bend.py BendProbe, BendBarProbe)
    "head_displacement": Output("m", "nscb: the loading head's travel (rigid head: |v| s(t) under the speed ramp; "
                                "between bars: the incident bar end's travel)."),
    "head_force": Output("N", "nscb: force of the head on the disc along the load axis (downwards), positive "
                         "pushing; between bars the 2-wave force (= `front_force`)."),
    "support_left_force": Output("N", "nscb: force of the pin at x = -span / 2 on the disc along the load axis "
                                 "(upwards), positive pushing."),
    "support_right_force": Output("N", "nscb: force of the pin at x = +span / 2, as `support_left_force`."),
    # crack tip (nscb; gpdwarp/parts/crack.py CrackTracker)
    "crack_tip_position": Output("m", "nscb: how far the crack has run along the ligament from the notch tip: the "
                                 "largest (X - X_tip) . e over the damaged particles connected through damaged "
                                 "neighbours to damage within 2 dx of the tip (reference positions); 0 before "
                                 "initiation, never decreasing."),
    "crack_speed": Output("m/s", "nscb: (p(t) - p(t - W)) / W of `crack_tip_position`, W = speed_window (5 us), dated "
                          "at the window's end (it lags by W / 2), resolved to about dx / W."),
    "crack_tip_x": Output("m", "nscb: reference position of the tip particle along the specimen plane's first axis "
                          "(native x); NaN before initiation."),
    "crack_tip_y": Output("m", "nscb: reference position of the tip particle along the plane's second axis (native y, "
                          "the load axis); NaN before initiation."),
    "split_pieces": Output("", "nscb, brazilian: number of fragments of at least 10% of the disc's mass "
                           "(SPLIT_SHARE, scenarios/nscb.py, scenarios/brazilian.py); 2 once the disc has split."),
    # triaxial (gpdwarp/parts/triaxial.py TriaxialProbe): platen_displacement, platen_force, support_force and area
    # as ucs's, the area the cylinder's cross-section pi R^2 of its nominal diameter
    "confining_pressure": Output("Pa", "triaxial: the cell's pressure p(t) on the cylinder's surface, "
                                 "compression-positive (it rises smoothly over pressure_time, then holds)."),
    "deviatoric_stress": Output("Pa", "triaxial: the platens' mean force over the area, sigma_1 - sigma_3 as a "
                                "triaxial cell reads it (the axial force beyond the pressure's), compression-positive; "
                                "the load the run's peak, events and stop read."),
    "axial_stress": Output("Pa", "triaxial: `confining_pressure` + `deviatoric_stress`, sigma_1, "
                           "compression-positive."),
    "axial_strain": Output("-", "triaxial: compression-positive nominal axial strain of the platens' stage: "
                           "`platen_displacement` since both platens touched the specimen (the pressure shortens it "
                           "by p / (3 K) before they start; to a record interval), over the height; 0 before."),
    "specimen_axial_strain": Output("-", "triaxial: compression-positive axial strain of a mid-height gauge (the "
                                    "layers nearest 1/4 and 3/4 of the height), from the start, the hydrostatic "
                                    "stage's included."),
    "radial_strain": Output("-", "triaxial: mean radial displacement of the rim particles over the middle half of "
                            "the height, over the radius, tension-positive (expansion positive)."),
    "volumetric_strain": Output("-", "triaxial: the mean of det F - 1 over the particles, tension-positive "
                                "(compaction negative): -p / K in the hydrostatic stage."),
    # brazilian (gpdwarp/parts/brazilian.py DiscProbe): platen_force, support_force as ucs's (jaws: the cylinders')
    "load": Output("N", "brazilian: the mean of the two platens' (or jaws') forces on the disc along the load axis, "
                   "positive pushing; the load the run's peak, events and stop read."),
    "splitting_stress": Output("Pa", "brazilian: 2 `load` / (pi D t), the ISRM's splitting tensile stress "
                               "sigma_BD."),
    "contact_width": Output("m", "brazilian: width across the disc of the particles the top platen (or jaw) "
                            "pushes, plus dx: the contact the lattice's disc has."),
    "centre_stress_across": Output("Pa", "brazilian: the mean Cauchy stress normal to the loaded diameter of the "
                                   "particles within dx of the disc's axis, tension-positive (Hondros's sigma_x)."),
    "centre_compressive_stress_along": Output("Pa", "brazilian: the same particles' stress along the loaded "
                                              "diameter, compression-positive (Hondros's sigma_y)."),
    "centre_stress_through": Output("Pa", "brazilian: their stress along the disc's axis, tension-positive (0 in "
                                    "Hondros's plane stress)."),
}

# summary.json (which keys a run has depends on its scene, loading and law)
SUMMARY_KEYS: dict[str, Output] = {
    # how the run ended (gpdwarp/run/runner.py), every summary
    "status": Output("", "Where the run stands: one of the `status` values below."),
    "stopped": Output("", "Why the run ended: one of the `stopped` reasons below (absent while running and after a "
                      "signal's checkpoint)."),
    "error": Output("", "null for a completed run; a failed one's error message (a guard's, naming step, time, field "
                    "and particle, or the exception's type and message)."),
    "resumes": Output("", "List of the resumes the run went through, each {step, time, checkpoint} of the checkpoint "
                      "it continued from (Run.resume); a completed summary has it only when resumed."),
    "step": Output("", "Running (written at the start) and interrupted summaries: the step reached."),
    "time": Output("s", "Interrupted summary: the simulated time reached."),
    "signal": Output("", "Interrupted summary: the signal that stopped the run (SIGINT, SIGTERM)."),
    "checkpoint": Output("", "Interrupted summary: the file of the checkpoint written at the signal "
                         "(checkpoint.npz)."),
    "resume": Output("", "Interrupted summary: the command that continues the run (gpdwarp run --resume DIR)."),
    "failure": Output("", "Failed summary (a guard): {step, time, field, particle, particle_count}, where the guard "
                      "refused the state and the first offending particle."),
    "last_good": Output("", "Failed summary (a guard): {step, time} of the last state the guards passed, or null."),
    "files": Output("", "Failed summary: the files to look at or resume from, by role (last_good_frame, diagnostic, "
                    "failed_state, last_checkpoint)."),
    "problems": Output("", "Failed summary (a guard): the parts of the failure report that could not be written, as "
                       "messages (usually empty)."),
    # the run's figures (Run.run_figures), every summary but a running one
    "particles": Output("", "Number of particles."),
    "neighbours_per_particle": Output("", "Mean number of neighbours of a particle (pairs / particles)."),
    "steps": Output("", "Time steps run, over all resumes."),
    "dt": Output("s", "The time step."),
    "simulated_time": Output("s", "Simulated time at the end."),
    "wall_seconds": Output("s", "Wall-clock time of the run, over all its resumes (machine-dependent)."),
    "particle_steps_per_second": Output("1/s", "particles x steps / wall_seconds, the run's speed "
                                        "(machine-dependent)."),
    # the energy balance (runner, over the history's energy_balance_error), completed runs
    "energy_balance_error": Output("-", "`energy_balance_error` of the last history row."),
    "energy_balance_error_min": Output("-", "Smallest `energy_balance_error` over the rows from the first at which 1% "
                                       "of the largest supplied energy (initial plus external work) is in."),
    "energy_balance_error_max": Output("-", "Largest `energy_balance_error` over the same rows."),
    # the run's events (gpdwarp/parts/fracture.py RunEvents), ucs and nscb
    "events": Output("s", "Time of each of the run's events, by name: first_damage (first failure), initiation "
                     "(0.1% failed), peak, post_peak_70 and post_peak_30 (the load below 70% / 30% of the peak "
                     "after it); the load is ucs `compressive_stress`, nscb `head_force`, triaxial `deviatoric_stress`, "
                     "brazilian `load`; events.json adds step, "
                     "load and frame."),
    # the peak and the cracking of a ucs or triaxial run (gpdwarp/parts/fracture.py summarize_fracture; the load ucs
    # `compressive_stress`, triaxial `deviatoric_stress`, the strain ucs `compressive_strain`, triaxial `axial_strain`)
    "peak_stress": Output("Pa", "ucs: the largest `compressive_stress` (compression-positive; between bars the "
                          "1-wave stress)."),
    "peak_strain": Output("-", "ucs: `compressive_strain` at the peak's record."),
    "peak_time": Output("s", "ucs, triaxial: time of the peak's record."),
    "first_damage_stress": Output("Pa", "ucs, triaxial: the load at the first record with a failed particle; null "
                                  "if none failed."),
    "initiation_threshold_fraction": Output("-", "ucs, triaxial: the damaged fraction that defines crack initiation, 0.001 "
                                            "(INITIATION_FRACTION)."),
    "crack_initiation_stress": Output("Pa", "ucs, triaxial: the load at the first record with `damaged_fraction` "
                                      ">= 0.1%; null if never."),
    "crack_initiation_strain": Output("-", "ucs, triaxial: the strain at that record; null if never."),
    "crack_initiation_time": Output("s", "ucs, triaxial: time of the first record with `damaged_fraction` >= 0.1%; nscb: the "
                                    "failure time (to the step) of the first particle to fail within 2 dx of the "
                                    "notch tip (gpdwarp/parts/crack.py); null if never."),
    "coalescence_time": Output("s", "ucs, triaxial: time of the first record with two or more fragments (the last record when "
                               "only the final recount finds them); null if the rock never came apart."),
    "coalescence_stress": Output("Pa", "ucs, triaxial: the load at that record; null if none."),
    "coalescence_strain": Output("-", "ucs, triaxial: the strain at that record; null if none."),
    # damage and fragments at the end (summarize_fracture; nscb the same keys where it writes them)
    "damage_law": Output("", "ucs, triaxial: the damage law's name (fault, particle, phasefield, none, or a plug-in's)."),
    "damaged_fraction": Output("-", "ucs, nscb, triaxial, brazilian: `damaged_fraction` at the end, the share of failed particles."),
    "tensile_fraction": Output("-", "ucs, triaxial: share of the particles failed in tension at the end."),
    "shear_fraction": Output("-", "ucs, triaxial: share of the particles failed in shear at the end."),
    "fragments": Output("", "ucs, nscb, triaxial, brazilian: number of fragments at the end, recounted from the final state (as the "
                        "history's `fragments`)."),
    "fragment_volumes": Output("m^3", "ucs, nscb, triaxial, brazilian: list of the fragments' volumes (particles x dx^3), largest first."),
    "fragment_masses": Output("kg", "ucs, triaxial: list of the fragments' masses, largest first."),
    "largest_fragment_share": Output("-", "ucs, triaxial: mass share of the largest component (bond-graph laws: of any size, "
                                     "debris included; particle law: the largest intact component)."),
    "fragment_min_particles": Output("", "ucs, nscb, triaxial, brazilian, laws with a bond graph (fault, phase field, none): the smallest "
                                     "fragment counted, in particles (10)."),
    "fragment_min_fraction": Output("-", "ucs, nscb, triaxial, brazilian, particle law: the smallest fragment counted, as a share of the "
                                    "particles (0.01)."),
    "fragments_by_min_size": Output("", "ucs, triaxial, laws with a bond graph: the fragment count for other minimum sizes, "
                                    "{1_particles, 10_particles, 100_particles, 1pct_mass, 5pct_mass}."),
    "broken_pair_fraction": Output("-", "ucs, triaxial, laws with a bond graph: share of the pairs broken at the end "
                                   "(DamageLaw.pair_state)."),
    "broken_pair_tensile_fraction": Output("-", "ucs, triaxial, laws with a bond graph: share of all pairs broken in tension "
                                           "(the mode of the end that broke them)."),
    "broken_pair_shear_fraction": Output("-", "ucs, triaxial, laws with a bond graph: share of all pairs broken in shear."),
    "failure_mode": Output("", "ucs, triaxial: the shear share of the broken pairs (particle law: of the failed particles) at "
                           "the end as a label: below 25% \"tensile splitting\", 25-75% \"mixed shear-tension\", "
                           "above 75% \"shear\", nothing broken \"intact\"."),
    # pieces, two ways, at the loss of capacity and at the end (FractureProbe.pieces_summary): ucs, nscb, triaxial,
    # brazilian
    "capacity_loss_time": Output("s", "ucs, nscb, triaxial, brazilian: time of the first record, once the rock has failed, with the load "
                                 "below 30% of its peak so far (ucs, triaxial, brazilian: stop_ratio; the load ucs "
                                 "`compressive_stress`, nscb `support_force`, triaxial `deviatoric_stress`, brazilian "
                                 "`load`); null if never."),
    "capacity_loss_load": Output("Pa or N", "ucs, nscb, triaxial, brazilian: the load at that record (ucs, "
                                 "triaxial a stress [Pa], nscb, brazilian a force [N]); null if never."),
    "pieces_paper_1pct_at_loss": Output("", "Pieces as the paper reads its pictures, at the loss of capacity: "
                                        "connected regions of breakable particles at damage < 0.5 over lattice "
                                        "neighbours (<= 1.05 dx) of at least 1% of the mass; null before it."),
    "pieces_paper_5pct_at_loss": Output("", "As `pieces_paper_1pct_at_loss`, of at least 5% of the mass."),
    "piece_shares_paper_at_loss": Output("-", "List of the mass shares of those pieces of at least 1%, largest first, "
                                         "at the loss of capacity."),
    "pieces_separated_1pct_at_loss": Output("", "Pieces that have come apart at the loss of capacity: components of "
                                            "the breakable particles over the pairs the law has not broken, of at "
                                            "least 1% of the mass; null before it."),
    "pieces_separated_5pct_at_loss": Output("", "As `pieces_separated_1pct_at_loss`, of at least 5% of the mass."),
    "piece_shares_separated_at_loss": Output("-", "List of the mass shares of the separated pieces of at least 1%, "
                                             "largest first, at the loss of capacity."),
    "cracked_share_at_loss": Output("-", "Share of the particles at damage >= 0.5 at the loss of capacity."),
    "pieces_paper_1pct_at_end": Output("", "As `pieces_paper_1pct_at_loss`, at the end of the run."),
    "pieces_paper_5pct_at_end": Output("", "As `pieces_paper_5pct_at_loss`, at the end."),
    "piece_shares_paper_at_end": Output("-", "As `piece_shares_paper_at_loss`, at the end."),
    "pieces_separated_1pct_at_end": Output("", "As `pieces_separated_1pct_at_loss`, at the end."),
    "pieces_separated_5pct_at_end": Output("", "As `pieces_separated_5pct_at_loss`, at the end."),
    "piece_shares_separated_at_end": Output("-", "As `piece_shares_separated_at_loss`, at the end."),
    "cracked_share_at_end": Output("-", "Share of the particles at damage >= 0.5 at the end."),
    # the loading and the rock of a ucs run (scenarios/ucs.py summarize)
    "loading": Output("", "ucs, nscb: platen (rigid platens or head) or shpb (split Hopkinson bars); brazilian: "
                      "platens (flat) or jaws (the ISRM's curved jaws)."),
    "jaw_contact": Output("", "brazilian with the jaws: what presses them, lattice (the staircase's outermost "
                          "particles) or outline (the disc's circle, each surface particle over its share of it)."),
    "cushion_stiffness": Output("Pa/m", "brazilian with the jaws: the cushion's stiffness per area, cushion_modulus / "
                                "cushion_thickness; null without a cushion (the penalty, nearly rigid)."),
    "seed": Output("", "ucs, nscb, triaxial, brazilian: seed of the Weibull strength draw."),
    "specimen_size": Output("m", "ucs, ucs-elastic: the prism's size (x, y, z; y the load axis in the scene's own "
                            "frame) as the lattice gives it, round(size / dx) cells along each axis; where it differs "
                            "from the nominal 50 x 60 x 20 mm the run says so under its banner."),
    "weibull_scale": Output("Pa", "ucs, nscb, triaxial, brazilian: the Weibull scale of the particles' sigma_c (the material's sigma_c, or "
                            "scaled by volume under strength_scaling = volume)."),
    "ramp_time": Output("s", "ucs: the platen's speed ramp from rest, the parameter or the scene's rule (computed also "
                        "between bars, where it is unused)."),
    "strain_rate": Output("1/s", "ucs: nominal strain rate, `speed` / 0.06 m (the paper's; between bars the striker "
                          "speed's); triaxial: `speed` / height."),
    "platen_speed_at_peak": Output("m/s", "ucs: the platen's speed at the peak time under its ramp; between bars the "
                                   "bar ends' closing speed at the peak record."),
    "strain_rate_at_peak": Output("1/s", "ucs: `platen_speed_at_peak` / 0.06 m; between bars the "
                                  "`three_wave_strain_rate` at the peak record."),
    "youngs_modulus_measured": Output("Pa", "ucs, ucs-elastic: slope of the mean platen stress (both platens' force "
                                      "over the area) against `specimen_compressive_strain`, least squares over the "
                                      "rows from 20% of the largest stress (gpdwarp/parts/uniaxial.py "
                                      "fit_elastic_constants); ucs over the rows before the first failure up to 0.4% "
                                      "strain; NaN with fewer than 3 rows."),
    "poisson_ratio_measured": Output("-", "ucs, ucs-elastic: slope of the mean lateral gauge strain against "
                                     "`specimen_compressive_strain` over the same rows."),
    # ucs-elastic (scenarios/ucs_elastic.py): the measured elastic constants against the input
    "youngs_modulus_input": Output("Pa", "ucs-elastic: the material's Young's modulus."),
    "youngs_modulus_error": Output("-", "ucs-elastic: measured / input - 1."),
    "youngs_modulus_nominal": Output("Pa", "ucs-elastic: the modulus from the nominal strain (platen travel) instead "
                                     "of the gauges, with the platen contact and end-zone compliance."),
    "poisson_ratio_input": Output("-", "ucs-elastic: the material's Poisson's ratio."),
    "poisson_ratio_error": Output("-", "ucs-elastic: measured / input - 1."),
    # the bars (loading = shpb; gpdwarp/parts/shpb.py): ucs and nscb
    "striker_speed": Output("m/s", "shpb: the striker's speed (the `speed` parameter)."),
    "striker_length": Output("m", "shpb: the striker's length, c / 2 x the pulse's duration."),
    "pulse_rise": Output("s", "shpb: rise (and fall) of the shaped incident pulse."),
    "incident_amplitude_strain": Output("-", "shpb: the incident pulse's plateau strain, v_s / (2 c), as a magnitude "
                                        "(the tension-positive `incident_strain` of the plateau is its negative)."),
    "bar_impedance": Output("kg/s", "shpb: the incident bar's impedance Z = rho c A [N s/m]."),
    "bar_wave_speed": Output("m/s", "shpb: the incident bar's wave speed c = sqrt(E / rho)."),
    "incident_gauge_distance": Output("m", "shpb: distance of the incident bar's gauge from the specimen face."),
    "transmitted_gauge_distance": Output("m", "shpb: distance of the transmitted bar's gauge from its face."),
    "force_imbalance_max": Output("-", "The ISRM equilibrium check: the largest |front - back| / mean of the two, over "
                                  "the rows from the first at 30% of the peak back force to its peak (ucs between "
                                  "bars: `front_force`, `back_force`; nscb, both loadings: `head_force`, "
                                  "`support_force`); absent when the load has not reached the back "
                                  "(gpdwarp/parts/shpb.py force_balance)."),
    "force_balance_from_time": Output("s", "Where that window starts: the first row at 30% of the peak back force."),
    "three_wave_vs_specimen_max": Output("-", "ucs between bars: the largest |3-wave stress - specimen mean axial "
                                         "stress| / 3-wave stress over the same window."),
    "three_wave_stress_at_peak": Output("Pa", "ucs between bars: `three_wave_stress` at the peak record "
                                        "(compression-positive)."),
    # nscb: the crack (gpdwarp/parts/crack.py summarize_crack)
    "first_damage_time": Output("s", "nscb, brazilian: the earliest failure time of any particle; null if none "
                                "failed."),
    "first_damage_distance_from_tip": Output("m", "nscb: in-plane distance from the notch tip of the particle(s) that "
                                             "failed first (the farthest of them); null if none failed."),
    "peak_crack_speed": Output("m/s", "nscb: the largest `crack_speed`."),
    "peak_crack_speed_time": Output("s", "nscb: its time."),
    "crack_tip_final": Output("m", "nscb: `crack_tip_position` at the end."),
    "crack_speed_window": Output("s", "nscb: the window W of `crack_speed` (speed_window)."),
    "ligament_length": Output("m", "nscb: the ligament, from the notch tip to the loaded edge."),
    "crack_crossing_time": Output("s", "nscb: first record with the crack tip within 2 dx of the loaded edge; null if "
                                  "never."),
    "mean_crack_speed": Output("m/s", "nscb: the crossed distance over crack_crossing_time - crack_initiation_time; "
                               "null if the crack never crossed."),
    # nscb: the forces (gpdwarp/parts/bend.py summarize_bend)
    "peak_head_force": Output("N", "nscb: the largest `head_force`."),
    "peak_head_force_time": Output("s", "nscb: its time."),
    "peak_support_force": Output("N", "nscb: the largest `support_force` (between bars the 1-wave force)."),
    "peak_support_force_time": Output("s", "nscb: its time."),
    "first_wave_arrival_time": Output("s", "nscb: the P-wave's travel time from the head's contact to the farther "
                                      "pin's."),
    "force_balance_max": Output("-", "nscb: the largest |head_force - support_force| / head_force over the rows from "
                                "`first_wave_arrival_time` to the peak head force (rows with a head force); null "
                                "without rows."),
    "force_balance_mean": Output("-", "nscb: the mean of the same over those rows; null without rows."),
    "force_balance_rows": Output("", "nscb: how many rows that is."),
    # nscb: the split and the notch (scenarios/nscb.py)
    "split_time": Output("s", "nscb, brazilian: first record with two fragments of at least 10% of the disc's mass each "
                         "(`split_pieces` >= 2); null if the disc did not split."),
    # triaxial (scenarios/triaxial.py summarize): the peak against the criterion, the hydrostatic stage, the planes
    "peak_deviatoric_stress": Output("Pa", "triaxial: the largest `deviatoric_stress`, sigma_1 - sigma_3 at the "
                                     "peak."),
    "peak_axial_stress": Output("Pa", "triaxial: sigma_1 at the peak, `confining_pressure` + "
                                "`peak_deviatoric_stress`."),
    "peak_axial_strain": Output("-", "triaxial: `axial_strain` at the peak's record."),
    "confining_pressure": Output("Pa", "triaxial: the pressure held, the parameter."),
    "hoek_brown_peak_deviatoric_stress": Output("Pa", "triaxial: sigma_1 - p at which the 3D Hoek-Brown criterion "
                                                "of a particle at the Weibull scale is met under sigma_2 = sigma_3 = p "
                                                "(gpdwarp/parts/triaxial.py hoek_brown_triaxial_peak)."),
    "peak_over_hoek_brown": Output("-", "triaxial: `peak_deviatoric_stress` / `hoek_brown_peak_deviatoric_stress`."),
    "hydrostatic_volumetric_strain": Output("-", "triaxial: `volumetric_strain` at the last record before the "
                                            "platens start (the pressure held); absent at p = 0."),
    "hydrostatic_volumetric_strain_expected": Output("-", "triaxial: -p / K of the rock, what that should be."),
    "bulk_modulus_measured": Output("Pa", "triaxial: -p over `hydrostatic_volumetric_strain`; null if that is not "
                                    "negative."),
    "start_time": Output("s", "triaxial: when the platens start closing, after the pressure's rise and its hold."),
    "pressure_time": Output("s", "triaxial: the pressure's rise time (the parameter, or 10 bar-wave transits of the "
                            "height)."),
    "crack_plane_angle": Output("deg", "triaxial: the median angle to the load axis of the shear cracks' planes "
                                "(the fault law's crack points, mode 2) at the end; null without shear cracks."),
    "failure_plane_angle": Output("deg", "triaxial: the angle to the load axis of the plane fitted through the "
                                  "first 5% of the particles to fail (gpdwarp/parts/triaxial.py plane_angle); null "
                                  "where they are no band (their thinnest spread above 0.6 of the next) or fewer "
                                  "than 10."),
    # brazilian (scenarios/brazilian.py summarize): the ISRM's figures and the elastic state against Hondros's
    "peak_load": Output("N", "brazilian: the largest `load`, P."),
    "tensile_strength": Output("Pa", "brazilian: sigma_t = 2 P / (pi D t), the ISRM's Brazilian tensile strength."),
    "contact_width": Output("m", "brazilian: `contact_width` at the first record at half the peak load."),
    "contact_width_share": Output("-", "brazilian: that width over the diameter."),
    "centre_stress_across_at_half_peak": Output("Pa", "brazilian: `centre_stress_across` at that record."),
    "centre_compressive_stress_along_at_half_peak": Output("Pa", "brazilian: `centre_compressive_stress_along` at that "
                                                           "record."),
    "hondros_centre_stress_across": Output("Pa", "brazilian: Hondros's centre sigma_x for that record's "
                                           "`splitting_stress` spread over that width (gpdwarp/parts/brazilian.py "
                                           "hondros_centre), tension-positive."),
    "hondros_centre_compressive_stress_along": Output("Pa", "brazilian: Hondros's centre sigma_y there, "
                                                      "compression-positive."),
    "hondros_across_error": Output("-", "brazilian: `centre_stress_across_at_half_peak` / Hondros's - 1."),
    "hondros_along_error": Output("-", "brazilian: `centre_compressive_stress_along_at_half_peak` / Hondros's - 1."),
    "centre_strength": Output("Pa", "brazilian: the sigma_BD at which Hondros's centre stresses for that width (plane "
                              "stress) meet the 3D Hoek-Brown criterion of a particle at the Weibull scale: the test's "
                              "sigma_t if it fails at the centre."),
    "centre_strength_lattice": Output("Pa", "brazilian: the same for the lattice's measured centre stresses at half "
                                      "the peak (their three components, the one through the thickness included)."),
    "tensile_strength_over_centre_strength": Output("-", "brazilian: `tensile_strength` / `centre_strength`."),
    "first_damage_distance_from_centre": Output("m", "brazilian: distance from the disc's axis of the first particle "
                                                "to fail."),
    "first_failures": Output("", "brazilian: how many particles count as the first failures (the first 1% to "
                             "fail)."),
    "first_failures_near_diameter": Output("-", "brazilian: share of them within 0.2 R of the loaded diameter."),
    "first_failures_tensile": Output("-", "brazilian: share of them failed in tension (`damage_mode` 1)."),
    "first_failures_mean_distance_from_centre": Output("m", "brazilian: their mean distance from the disc's axis."),
    "damage_near_diameter": Output("-", "brazilian: share of all failed particles within 0.2 R of the loaded "
                                   "diameter at the end."),
    "notch_length_lattice": Output("m", "nscb: the notch's length as the lattice cuts it."),
    "notch_width_lattice": Output("m", "nscb: the notch's width as the lattice cuts it."),
    # nscb: the toughness (gpdwarp/parts/bend.py nscb_toughness)
    "geometry_factor": Output("-", "nscb: Y' of the ISRM SCB fit (Kuruppu et al. 2014), 3.71 for the paper's disc."),
    "fracture_toughness": Output("Pa m^0.5", "nscb: K_Id = Y' P sqrt(pi a) / (2 R B) at the peak `support_force` "
                                 "(between bars the 1-wave force)."),
    "fracture_toughness_time": Output("s", "nscb: the time of that peak."),
    "loading_rate": Output("Pa m^0.5/s", "nscb: K-dot, the least-squares slope of K_I(t) over the rows from 30% of "
                           "the peak force to the peak; null with fewer than 2 rows."),
    "peak_after_initiation": Output("s", "nscb: fracture_toughness_time - crack_initiation_time, how long after the "
                                    "crack started at the notch tip the force peaked; absent if either is null."),
}

# summary.json "stopped": why the run ended
STOPPED_REASONS: dict[str, str] = {
    "answered": "The scene's question was answered (its `done(history)`): ucs once both platen (or bar-end) loads "
                "have fallen below stop_ratio of the peak stress, some rock has failed and the fragment count has "
                "not changed for settle_time; nscb once the disc has split (`split_pieces` >= 2) plus settle_time. "
                "triaxial once the deviatoric stress has fallen below stop_ratio of its peak after some rock failed; "
                "brazilian once the disc has split plus settle_time, or once the load has stayed below stop_ratio of "
                "its peak for settle_time. ucs-elastic never answers.",
    "time cap": "The scene's time cap was reached: ucs at strain_cap x 0.06 m / speed plus half the ramp (between "
                "bars plus the pulse's rise), ucs-elastic at strain_end x 0.06 m / speed plus half the ramp, nscb "
                "at time_cap, triaxial at start_time plus strain_cap x height / speed plus half the ramp, brazilian at "
                "time_cap.",
    "guard": "A guard refused the state (non-finite value, runaway speed, a particle out of the domain or through "
             "a rigid body, a broken energy balance; gpdwarp/run/guards.py); status failed, see `error`, "
             "`failure` and `files`.",
    "exception": "Any other exception stopped the run (status failed; a second Ctrl-C, KeyboardInterrupt, gives "
                 "status interrupted without a new checkpoint); see `error`.",
}

# summary.json "status"
STATUSES: dict[str, str] = {
    "running": "The run has started (or resumed) and not ended; the file then holds `status`, `step` and "
               "`resumes` only.",
    "completed": "The run ended normally, answered or at its time cap: every figure of the scene is written.",
    "interrupted": "SIGINT or SIGTERM stopped the run after a checkpoint (`signal`, `checkpoint`, `resume`: "
                   "`gpdwarp run --resume DIR` continues it), or a second Ctrl-C stopped it at once "
                   "(`stopped`: exception).",
    "failed": "A guard (`stopped`: guard) or an exception (`stopped`: exception) stopped the run; `error` says "
              "why; the last good frame, a diagnostic VTK and the refused state are kept (`files`).",
}

# the energy ledger's terms among the history's columns (core/energy.py EnergyLedger): what is held or was
# dissipated (their sum is the tracked energy), what was put in, the re-forming energy (a numerical source,
# booked), and the balance's error; tracked = supplied + reform_energy + energy_excess
LEDGER = {
    "stored": ("kinetic_energy", "strain_energy", "contact_energy", "particle_contact_energy",
               "cylinder_contact_energy"),
    "dissipated": ("damage_dissipation", "friction_dissipation", "viscous_dissipation", "hourglass_dissipation"),
    "supplied": ("external_work",),
    "numerical": ("reform_energy",),
    "error": ("energy_excess",),
}


# what each of the ledger's roles means (markdown's ledger table)
LEDGER_ROLES = {
    "stored": "held (tracked)",
    "dissipated": "dissipated (tracked)",
    "supplied": "supplied",
    "numerical": "numerical source (booked)",
    "error": "the balance's error",
}

INTRODUCTION = """\
Every output a run writes, with its unit and meaning: the VTK frames' point fields, the crack files' fields,
the columns of `history.csv`, the keys of `summary.json`, and the values of its `stopped` and `status`.
Units are SI as the files hold them (m, s, kg, Pa, N, J); `-` is a dimensionless ratio or share, an empty
unit a count, index, label, flag or mapping; a list or mapping of quantities carries its entries' unit. Stress is
tension-positive (Cauchy stress; a compressed specimen has negative `stress_yy`); names that start with
`compressive_` are compression-positive, and so are the forces on the specimen and the quantities an entry
says so of. Which names a run has depends on its scene (ucs, ucs-elastic, nscb), its loading (platen, shpb)
and its damage law (fault, particle, phasefield, none); an entry says where it appears when not everywhere.

This file is made from `gpdwarp/core/outputs.py`; regenerate it with
`python -m gpdwarp.core.outputs > docs/outputs.md`. `tests/test_outputs.py` runs every shipped scene,
loading and damage law and fails when a run writes a name without an entry there, or when this file is
not what the module makes.
"""

SECTIONS = (
    ("Frame fields (`frames/frame_NNNNNN.vtu`)",
     "One vertex per particle at its current position [m], indexed with simulated times by `frames.pvd`."),
    ("Crack-file fields (`frames/cracks_NNNNNN.vtu`)",
     "Laws with crack points (the fault law): one vertex per cracked particle at crack damage >= 0.5, at its "
     "current position [m], indexed by `cracks.pvd`."),
    ("`history.csv` columns",
     "One row per record interval; the columns a run has depend on its scene, loading and law."),
    ("`summary.json` keys",
     "Written at the end (and at the start, on an interrupt and on a failure, with fewer keys); the keys a "
     "run has depend on its scene, loading and law. A figure the run could not measure is null or absent, as its "
     "entry says."),
    ("`stopped` reasons", "`summary.json`'s `stopped`: why the run ended."),
    ("`status` values", "`summary.json`'s `status`."),
)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _table(rows) -> list[str]:
    lines = ["| name | unit | meaning |", "| --- | --- | --- |"]
    lines += [f"| `{name}` | {_cell(unit)} | {_cell(meaning)} |" for name, unit, meaning in rows]
    return lines


def markdown() -> str:
    """docs/outputs.md: one table per kind of output."""
    kinds = (FRAME_FIELDS, CRACK_FIELDS, HISTORY_COLUMNS, SUMMARY_KEYS, STOPPED_REASONS, STATUSES)
    lines = ["# Outputs", "", INTRODUCTION.rstrip("\n")]
    for (title, text), table in zip(SECTIONS, kinds):
        rows = [(name, "", entry) if isinstance(entry, str) else (name, entry.unit, entry.meaning)
                for name, entry in table.items()]
        lines += ["", f"## {title}", "", text, "", *_table(rows)]
    lines += ["", "## The energy ledger", "",
              "The terms of the energy balance among the history's columns (`gpdwarp/core/energy.py` "
              "EnergyLedger; `LEDGER` in `gpdwarp/core/outputs.py`): what is held and what was dissipated sum to "
              "the tracked energy; the supplied energy is the initial energy (the tracked energy at the first "
              "record, less the work and re-forming energy booked by then) plus the external work; the re-forming "
              "energy is a numerical source, booked so that it is seen; what is left is the error:", "",
              "    tracked = supplied + reform_energy + energy_excess", "",
              "and `energy_balance_error` is `energy_excess` over the largest supplied energy so far.", ""]
    rows = [(name, HISTORY_COLUMNS[name].unit, f"{LEDGER_ROLES[role]}: {HISTORY_COLUMNS[name].meaning}")
            for role, names in LEDGER.items() for name in names]
    lines += _table(rows)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")


def units_comment(names, table: dict[str, Output]) -> str:
    """An XML comment naming the units of the fields `names` (an entry's unit, "-" where it has none, "?"
    where the table has no entry), for the head of a VTK frame file."""
    units = ", ".join(f"{n} [{(table[n].unit or '-') if n in table else '?'}]" for n in names)
    return f"<!--units (SI; docs/outputs.md): {units}-->"
