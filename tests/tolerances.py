"""Named test tolerances, each with its reason.

A published table is matched to half a unit of its last printed digit unless an erratum is
documented in docs/reproduction.md.  Keep one section per area.
"""

from __future__ import annotations

# --- geometry -------------------------------------------------------------------------------
# Known-answer (null-space) sets, issue 2: the fits must recover the feature built into the data
# to 1e-9 mm and 1e-9 rad.  The data sit 1000-5000 mm from the origin, so their coordinates carry
# ~5e-13 mm of rounding; the worst deviation found over 10 000 sets per feature is ~2e-11 mm.
GEOMETRY_KNOWN_LENGTH_MM = 1e-9
GEOMETRY_KNOWN_ANGLE_RAD = 1e-9
# Noise-free points (exact feature): every method, algebraic ones included, is exact; relative
# to the feature size, a few hundred ulps of the coordinates' magnitude (≤ 5000 mm / size).
GEOMETRY_EXACT_RTOL = 1e-9
# Rigid motions / reordering change only rounding: same results to this relative tolerance
# (scaled by the data's extent; generous for short arcs, whose conditioning amplifies rounding).
GEOMETRY_EQUIVARIANCE_RTOL = 1e-7
# A least-squares optimum: a perturbed candidate may undercut it only by cost rounding.
GEOMETRY_COST_RTOL = 1e-12
# Reported standard errors against the scatter of seeded Monte Carlo estimates (400 trials):
# the sample standard deviation has a relative standard error of 1/sqrt(2*400) = 3.5 %, so
# 15 % is above four of its standard errors.
GEOMETRY_STDERR_RTOL = 0.15
# Short-arc bias (60° arc, r = 50 mm, σ = 0.5 mm, 30 points): "significantly" = beyond this many
# Monte Carlo standard errors of the mean.
GEOMETRY_BIAS_SE = 5.0
# ... and "not biased" = a mean error below this fraction of the estimator's own standard
# deviation (bias² < 1 % of the mean squared error).  Not "within Monte Carlo error of zero":
# with 20 000 trials the geometric fit shows a small, real +0.09 mm (4.6 % of its 2.0 mm
# scatter), the O(σ²/n) nonlinearity bias every consistent circle fit has on short arcs.
GEOMETRY_BIAS_OF_STD = 0.1

# --- probe ----------------------------------------------------------------------------------
# probe-core (model, calibrate, localize, validate, performance, simulate)
# Noise-free data exact by construction (issue 3 "done when"): t recovered to 1e-9 mm and a to
# 1e-9; the data are built with ~1e-13 mm rounding so this leaves four orders of margin.
PROBE_KNOWN_T_MM = 1e-9
PROBE_KNOWN_A = 1e-9
# Noise-free plane and line fits of exact data (localization, λ method, angle block): double
# rounding of coordinates of magnitude ~500 mm.
PROBE_EXACT_PLANE = 1e-10
# A calibration's standard errors against the scatter of the estimates over seeded simulations:
# with N = 300 trials the sample standard deviation of a standardized error has a relative
# standard error 1/sqrt(2N) ≈ 0.04; 0.2 is five of those.
PROBE_ZSCORE_STD_ATOL = 0.2
# "In kind" reproduction of Tables 2–4 (Sec. 9): the simulated errors must be within a factor of
# ten of the paper's (a single experiment, with unknown artifact size and position).
PROBE_TABLE_FACTOR = 10.0
# probe-design (design, uncertainty)
# Exact-by-construction data solved through the centred QR and the batched Monte Carlo normal
# equations (κ of the centred G ~ 1e2): rounding of ~500 mm coordinates, far below 1e-9 mm.
PROBE_EXACT_MM = 1e-9
# Analytic Jacobian of the least-squares estimator against forward differences with step 1e-4:
# the truncation error is relative O(step · curvature) ≈ 1e-4..1e-3 of each entry.
PROBE_JACOBIAN_RTOL = 5e-3
# Monte Carlo standard deviations (M = 40 000) against linear propagation: the relative standard
# error of a sample standard deviation is 1/sqrt(2M) = 0.35 %; 2 % is above five of those and
# leaves room for the (tiny) non-linearity of the well-conditioned case.
PROBE_MC_VS_LINEAR_RTOL = 0.02
# Coverage of 95 % intervals over N seeded simulated calibrations and six parameters: the
# estimates of one calibration are correlated, so the pooled proportion is judged with the
# per-parameter binomial s.e. sqrt(0.95·0.05/N) (1.1 % at N = 400); ±3.5 % is above three.
PROBE_COVERAGE_ATOL = 0.035
# Numerical α_min (Brent's method, xtol 1e-10 deg) against our closed forms.
PROBE_ALPHA_MIN_DEG = 1e-7
# probe-metrology (budget, Type B, qualification; owner gum)
# Monte Carlo trials are kept as float32 deviations from the estimate: half an ulp of float32
# (6e-8 relative) of deviations up to 0.05 mm is 3e-9 mm; 5e-9 mm covers it.
PROBE_MC_STORAGE_MM = 5e-9
# GUM H.1 (end-gauge calibration), values printed to two significant digits: u_c = 32 nm and
# U_99 = 93 nm to half a unit of the last digit (0.5 nm); ν_eff(d) = 25.6 from inputs rounded
# to 2 digits, our unrounded 25.45: 0.3.
GUM_H1_NM = 0.5
GUM_H1_DOF = 0.3
# Reduced against direct Monte Carlo with Type B inputs (40 000 trials each): two independent
# sample standard deviations differ with relative s.e. sqrt(2/(2M)) = 0.5 %; 3 % is six of them
# plus the reduced draw's Gaussian stand-in for the bounded per-reading CMM error.
PROBE_TYPEB_MC_RTOL = 0.03
# Sec. 8's α_min formula evaluated as printed, checked against the values quoted in the shared
# reference transcriptions (reference/README.md: 26° at θ_max = 10°, 5.5° at 30°): half a unit
# of the last quoted digit.
PROBE_ALPHA_FORMULA_DEG = 0.5

# probe-artifacts (sphere, unknown planes, robust losses, conditioning; issue 14, 10 item 7)
# Known-answer (null-space) sets ~1000 mm from the origin, and exact data with planted gross
# errors for Tukey's biweight: the truth to 1e-9 mm / 1e-9 (issue 14 "done when"); the worst
# found over 200 sets per case is 1.3e-12 (python -m honed.probe.reference known-answer).
PROBE_KNOWN_ANSWER = 1e-9
# Huber and soft-L1 on exact data with gross errors: their nonzero influence c·σ̂ per outlier,
# σ̂ held at the rounding floor (1e-13 of the coordinates, 1e-10 mm at 1000 mm), leaves a bias
# of up to 5e-10 over 200 sets per case (one soft-L1 set in 200, a sphere with fitted radius and
# |a| = 1, settles at 1.4e-7: docs/probe.md); the seeded test sets stay within the 1e-9.
PROBE_KNOWN_ANSWER_BOUNDED_INFLUENCE = 1e-9
# Coverage guards in make test (reduced-size studies, seeded): the pooled coverage of the
# nominal 95 % intervals within this of 0.95.  With N = 200 trials one parameter's binomial
# standard error is 1.5 %; the pooled value over correlated parameters is at least as precise,
# and 3.5 % is the 93–97 % band plus one and a half of those standard errors.
PROBE_COVERAGE_GUARD_ATOL = 0.035
# Outliers of 10–30 σ planted in 5 % of the readings: the full study (docs/probe.md) detects all
# of them with the robust losses; the guard asks for 95 %.
PROBE_OUTLIER_DETECTION_MIN = 0.95
# The outlier test's family-wise false-alarm rate is α = 1 %; over N = 200 seeded clean
# calibrations the observed rate has a binomial standard error of 0.7 %: 3.5 % is above 3 s.e.
PROBE_FALSE_ALARM_MAX = 0.035
# "Do not move the robust estimate beyond its uncertainty": the 95th percentile, over trials and
# parameters, of |θ̂(with outliers) − θ̂_LS(without)| / u(θ̂).  Part of it is the change of
# estimator alone (95 % efficiency: ~0.25 u without any outlier).
PROBE_OUTLIER_SHIFT_P95 = 1.0
# Sphere plan: predicted standard errors against the scatter of 300 simulated calibrations (the
# relative standard error of a standard deviation from 300 draws is 4 %; 15 % is above 3.5).
PROBE_PLAN_STDERR_RTOL = 0.15
# Joint adjustment of touch points and readings (scipy least_squares, independent code) against
# the sequential localize_sphere + calibrate_probe_sphere: the same estimate to the solvers'
# tolerance (~1e-12 mm) and the same covariance to 1e-6 of sqrt(C_ii C_jj) (both are linearized
# at the same solution; they differ by the solvers' stopping points).
PROBE_JOINT_T_MM = 1e-9
PROBE_JOINT_COV_RTOL = 1e-6

# --- doe ------------------------------------------------------------------------------------
# Printed natural-unit coefficients of Eqs. (5)-(8) vs the least-squares refit of Table 3 with
# the paper's terms: all agree to 0.3 % except the v·f coefficients (0.6 %) and v in Eq. (6)
# (0.57 %), consistent with the paper expanding rounded coded coefficients.
DOE_EQ_COEF_RTOL = 7e-3
# ... or within 5e-4 absolute: the small coefficients of v-terms (v spans 10-38 m/min) are
# printed with 3 significant digits and differ by up to 4.4e-4 (< 2 % of their stderr).
DOE_EQ_COEF_ATOL = 5e-4
# Eq. (4) (sigma_c) does not reproduce from Table 3 (erratum): the printed coefficients differ
# from the refit by 0.07-0.35 standard errors; they are statistically indistinguishable.
DOE_SIGMA_C_STDERR_TOL = 0.4
# DIMI intercept differs by 2.2 % (0.02 standard errors) from the refit (erratum, docs).
DOE_DIMI_INTERCEPT_RTOL = 0.03
# Table 5 lack-of-fit SS recomputed from the printed equations: the paper used unrounded
# coefficients; the 4-decimal printed ones change SS by at most 0.15 %.
DOE_LOF_PRINTED_RTOL = 2e-3
# Table 5 F ratios (2 decimals) from the printed equations: rounding of SS and MS.
DOE_LOF_F_ATOL = 0.015
# Table 5 critical F: F(11, 3; 0.95) = 8.763 is printed 8.77 (table interpolation).
DOE_FCRIT_ATOL = 0.01
# Correlations of Sec. 2.6: printed to 4 decimals.
DOE_CORR_ATOL = 5e-5
# Table 6, T (1 decimal) and d1, d2 (3 decimals): half a unit of the last printed digit.
DOE_T6_T_ATOL = 0.05
DOE_T6_D_ATOL = 5e-4
# Table 6 DIMI from Eq. (7) with 0.0216 v: group IV to 0.01 µm, II and III within 0.5 µm
# (the paper's program evidently used slightly different coefficients; docs).
DOE_T6_DIMI_ATOL = 0.5
# Table 6 sigma_c, sigma_l from Eqs. (4)-(5): within 1 MPa and 0.11 MPa (docs).
DOE_T6_SIGMA_C_ATOL = 1.0
DOE_T6_SIGMA_L_ATOL = 0.11
# Optimizer vs exhaustive grids: log D is compared, the grid resolves the optimum to ~1e-4.
DOE_OPT_D_ATOL = 1e-6
# R desirability vignette (Kuhn 2016): R prints 7 significant digits, so a printed value is
# matched to half a unit of its 7th digit; a 4-decimal "Non-informative value" to 5e-5.
DESIRABILITY_R7_RTOL = 5e-7
DESIRABILITY_R4_ATOL = 5e-5
# A local optimum: no feasible step of 0.1-2 % of the ranges may raise D by more than rounding
# (SLSQP stops at ftol 1e-12 on log D; D ~ 1 so 1e-9 absolute leaves three orders of margin).
DOE_LOCAL_OPT_ATOL = 1e-9
# Intervals at the optimum vs honed.doe.rsm.predict_response: the same formula through the
# natural-unit polynomial and its covariance instead of the QR factor; rounding only.
DOE_INTERVAL_RTOL = 1e-9
# A spec's region through the workflow: an active sphere or linear constraint at the optimum
# holds with equality to SLSQP's constraint tolerance (~1e-10 on the coded scale); 1e-6 [coded
# units or natural units of order 10] leaves a margin for the unit conversion.
DOE_SPEC_REGION_ATOL = 1e-6

# --- edge -----------------------------------------------------------------------------------
# edge statistics (variability, forces, study)
# Closed-form sums of squares and F ratios against hand-computed values: only rounding of the
# hand-computed 7-8 digit constants.
EDGE_EXACT_RTOL = 1e-6
# Our REML against statsmodels MixedLM (and against ANOVA estimates on balanced data): both
# optimizers stop at a relative gradient of ~1e-5..1e-6 of the restricted likelihood.
EDGE_REML_RTOL = 2e-3
# A textbook table printed to two decimals: half a unit of the last printed digit.
EDGE_PRINTED_2DP = 0.005
# Analytic gradient and Hessian of the restricted likelihood against central differences with
# step 1e-5 (truncation ~1e-10 of O(1) derivatives, rounding ~1e-11).
EDGE_DERIVATIVE_RTOL = 1e-6
# Profile deviance at our limits, recomputed by a dense-matrix REML re-optimized with
# Nelder-Mead (xatol 1e-10 on log variances): it stops within ~1e-6 of the maximum.
EDGE_PROFILE_DEVIANCE_ATOL = 1e-4
# lme4's confint(method = "profile") interpolates the profile by splines on the σ scale
# through ~20 computed points: its limits carry ~1e-4 relative error (observed 1.5e-4).
EDGE_LME4_PROFILE_RTOL = 5e-4
# REML estimates against lme4 run with bobyqa at rhoend 1e-10: both at the optimum to ~1e-8;
# lme4 prints 10 significant digits.
EDGE_LME4_REML_RTOL = 1e-6
# Coverage of a 95 % interval over N seeded simulated studies: within this many binomial
# standard deviations sqrt(0.95·0.05/N) of 95 % (3: a correct interval fails by chance with
# probability 0.3 %; the seed makes the test deterministic, the band says why it is set so).
EDGE_COVERAGE_SD = 3.0
# edge radius (profiles, hone-radius fits, X3P)
# Noise-free synthetic profiles: the hone polyline is sampled with 20001 points, so the model
# matches the truth to ~1e-6 µm; the fits stop when the Newton step at the estimate is below
# 10 % of a standard error (quadratic convergence: far less is left).
EDGE_RADIUS_EXACT_RTOL = 1e-5
# Form factors on noise-free conic hones: the faces come from the circular model, which a
# K != 1 hone pulls slightly; 3 % of Sγ, Sα and K covers K in 0.5..2.
EDGE_FORM_FACTOR_RTOL = 0.03
# The accuracy targets (σz ≤ 0.25 µm, r ≥ 10 µm, 2 % spikes): |bias| ≤ 1 % of r and
# the reported standard error within ±25 % of the observed spread.
EDGE_RADIUS_BIAS_PCT = 1.0
EDGE_STDERR_RATIO_RANGE = (0.75, 1.25)
# Simulated Schimmel study (tests/reference/test_schimmel.py): one realisation of a random study
# against the paper's rounded statements.
# A set mean is within this many standard errors of the paper's offset (3 SE: 0.3 % two-sided).
EDGE_SET_MEAN_SE = 3.0
# Scale statistics (mean absolute deviation, IQR) from 8 clustered inserts: relative standard
# error ~15-20 %, so about 2 standard errors.
EDGE_SCALE_RTOL = 0.35
EDGE_IQR_RTOL = 0.40
# Largest distance from nominal to one of 8 insert-mean limits: an extreme value whose spread
# across simulated studies is ~4 µm.
EDGE_EXTREME_ATOL_UM = 7.0
# Mean R² of 12 five-point parabolas: each R² has sd ~0.25, so 2 standard errors of the mean.
EDGE_MEAN_R2_ATOL = 0.15
# Median P-value over 300 simulated studies within this factor of the paper's P (Monte Carlo
# error of the median ~15 %; the factor states "typical", not "equal").
EDGE_P_MEDIAN_FACTOR = 2.0

# --- io: X3P files -------------------------------------------------------------------------
# float64 heights go µm -> m (÷1e6) -> file -> m -> µm (×1e6): two roundings, at most 2 ulp.
X3P_FLOAT64_RTOL = 4.5e-16
# float32 storage: one rounding to 24 bits (2^-24 = 6e-8) plus the float64 steps above.
X3P_FLOAT32_RTOL = 1.2e-7
# Integer storage rounds (z - offset) / increment to the nearest integer: half an increment,
# plus float64 rounding of the scale and offset (relative 1e-9 of the step covers it).
X3P_INTEGER_HALF_STEPS = 0.5 + 1e-9

# --- scale (honed.parallel, workloads, desirability robustness) ------------------------------
# Monte Carlo estimates (a mean, a standard deviation, a proportion) are compared with their
# analytic values within this many of their own standard errors: 5 SE is exceeded with
# probability 6e-7 by chance, so a failure means a wrong formula, not bad luck.
MC_STANDARD_ERRORS = 5.0

# --- doe numerics (tests/reference/test_nist_strd.py) -----------------------------------------
# NIST prints certified values to 15 significant digits: the exact rational least-squares
# solution of the printed data may differ from them by half a unit in the 15th digit, i.e. at
# most 5e-15 relative (measured: 4.6e-15, Filip).
STRD_CERTIFIED_RTOL = 5e-15
# "At least what numpy.linalg.lstsq achieves": compared digit for digit up to this many correct
# digits.  Beyond ~12 digits both are at the noise of double-precision data (15-16 significant
# digits, certified values rounded to 15): numpy's own LRE on Norris B0 moves from 12.3 to 12.8
# between two equivalent codings of the same data.
STRD_LRE_FLOOR = 12.0
# The fewest correct digits honed keeps on any certified coefficient or standard error, raw or
# coded (measured 11.7, Wampler5 B0, whose noise is 20 times its signal): 0.7 digit of margin
# for other BLAS/long-double platforms.
STRD_HONED_MIN_LRE = 11.0
# Filip (10th-degree polynomial, the hardest set): honed keeps 14.0-14.5 digits raw and coded.
STRD_FILIP_MIN_LRE = 13.0
# Delta-method standard error of the stationary point (root-mean-square over the simulations)
# against the spread of 400 seeded simulated CCDs (noise 2 % of the curvature): the sample SD
# has a relative standard error of 1/sqrt(800) = 3.5 %, plus the delta method's own O(σ²)
# bias; 15 % is above four of those.
DOE_STATIONARY_SE_RTOL = 0.15

# --- spc / store ----------------------------------------------------------------------------
# A published table or worked example is matched to half a unit of its last printed digit
# (Montgomery, Appendix VI, and the examples of Chapters 6 and 8); the cells that differ by
# more are listed, with the reason, in tests/unit/test_spc_constants.py and docs/spc.md.
SPC_HALF_UNIT = 0.5
# Computed d2 against the closed forms 2/√π (n = 2) and 3/√π (n = 3) and d3 against
# √(2 - 4/π) (n = 2): adaptive quadrature to 1e-12 plus the trapezoid grid of d3.
SPC_CONSTANT_EXACT_ATOL = 1e-9
# Montgomery's Example 6.1 limits are printed from x̿ and R̄ rounded to 0.001 mm: from the
# unrounded data they can differ by the rounding of x̿ (0.0005 mm), of A2·R̄ (0.577 · 0.0005
# mm) and of the printed limit (0.0005 mm): 0.0013 mm.
SPC_EXAMPLE_ROUNDED_MM = 0.0013
# Coverage of 95 % capability intervals over N seeded simulated samples: binomial standard error
# sqrt(0.95·0.05/N) = 1.1 % at N = 400; ±3.5 % is more than three of them (and leaves room
# for the approximation error of Bissell's interval at n = 50).
SPC_COVERAGE_ATOL = 0.035

# --- doe workflows and files (tests/unit/test_workflows_doe.py) -----------------------------
# Two least-squares codes (honed's QR in extended precision, statsmodels' pinv) on Table 3's
# well-conditioned coded 2fi model agree to ~1e-13 relative; 1e-9 leaves four orders.
DOE_PREDICT_RTOL = 1e-9
# A noise-free quadratic: the stationary point and the eigenvalues are exact up to rounding of
# the fit (~1e-13 in coded units); 1e-9 natural/coded units leaves the same margin.
DOE_STATIONARY_EXACT = 1e-9

#: The workbench's profiler model (polynomial coefficients and covariance shipped as JSON, in
#: coded units) against the fit's own evaluation and predict_response: both are the same
#: linear algebra in float64 on coded factors, so they agree to rounding; 1e-9 relative leaves
#: room for the different summation order of the expanded polynomial.
WEB_MODEL_RTOL = 1e-9

# Sample statistics of seeded standard-normal deviates (the Monte Carlo's Box–Muller draw)
# against their exact values: within 5 standard errors of the statistic (two-sided 5.7e-7 for a
# correct generator, so a seeded test does not fail by chance, while a wrong variance, a lost
# pair independence or a biased tail is off by tens of standard errors at 10^6 deviates).
MC_NORMAL_STDERRS = 5.0
