"""Figures the paper reports (Yin et al.; PHYSICS.md section 5), for side-by-side tables. SI units."""

MPA = 1.0e6
SPECIMEN_HEIGHT = 0.060  # m; strain rate = speed / height

# dynamic uniaxial compression, keyed by (omega, speed [m/s]); None where the paper gives nothing
UCS = {
    (20.0, 2.0): dict(sample=1, initiation=112.60 * MPA, peak=123.58 * MPA, peak_strain=0.00357, fragments=3),
    (10.0, 2.0): dict(sample=2, initiation=None, peak=None, peak_strain=None, fragments=6),
    (5.0, 2.0): dict(sample=3, initiation=61.2 * MPA, peak=79.25 * MPA, peak_strain=0.00271, fragments=">6"),
    (20.0, 0.06): dict(sample=4, initiation=78.26 * MPA, peak=92.01 * MPA, peak_strain=0.00271, fragments=2),
    (20.0, 0.4): dict(sample=5, initiation=92.09 * MPA, peak=96.44 * MPA, peak_strain=None, fragments=None),
    (20.0, 4.0): dict(sample=6, initiation=125.32 * MPA, peak=134.30 * MPA, peak_strain=0.00331, fragments=None),
    (20.0, 8.0): dict(sample=7, initiation=103.03 * MPA, peak=145.77 * MPA, peak_strain=None, fragments=10),
    (20.0, 10.0): dict(sample=8, initiation=143.57 * MPA, peak=173.13 * MPA, peak_strain=None, fragments=12),
    (20.0, 20.0): dict(sample=9, initiation=65.74 * MPA, peak=175.79 * MPA, peak_strain=None, fragments=10),
    (20.0, 30.0): dict(sample=10, initiation=80.32 * MPA, peak=180.72 * MPA, peak_strain=None, fragments=13),
    (20.0, 40.0): dict(sample=11, initiation=108.23 * MPA, peak=189.42 * MPA, peak_strain=None, fragments=20),
}

# Table 4: dynamic increase factor, peak / peak at 0.06 m/s, by speed [m/s]
DIF = {0.06: 1.000, 0.4: 1.047, 2.0: 1.345, 4.0: 1.458, 8.0: 1.583, 10.0: 1.784, 20.0: 1.908, 30.0: 1.962, 40.0: 2.056}
POWER_LAW_EXPONENT = 0.117  # sigma = a (strain rate)^n fitted by the paper; Grady and Lipkin: n < 1/3
