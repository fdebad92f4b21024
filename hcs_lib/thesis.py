"""Numbers printed in the thesis, kept in one place for side-by-side comparison.

Nothing in this module is used to compute a result: these values are what the
book's computed numbers are set beside.
"""
from __future__ import annotations

#: Table A-1 per run (rows: roads #1, #2, #3): mean v (mi/h), std v (mi/h), std omega (rad/s),
#: std delta (rad), mean phi (kN), std phi (kN), off-road (%).
TABLE_A1_COLUMNS = ("v mean (mi/h)", "v std (mi/h)", "omega std (rad/s)", "delta std (rad)",
                    "phi mean (kN)", "phi std (kN)", "off road (%)")
TABLE_A1 = {
    "Larry": [(71.8, 8.1, 0.183, 0.064, 1.70, 2.41, 1.31),
              (71.1, 7.2, 0.194, 0.072, 1.81, 2.35, 0.80),
              (73.7, 8.0, 0.200, 0.081, 2.04, 2.35, 2.05)],
    "Curly": [(63.1, 12.2, 0.174, 0.057, 1.38, 2.43, 2.94),
              (62.7, 9.5, 0.174, 0.056, 1.31, 1.85, 2.33),
              (64.0, 8.6, 0.178, 0.056, 1.29, 1.37, 2.43)],
    "Moe": [(70.8, 8.3, 0.201, 0.073, 1.90, 3.26, 1.75),
            (69.1, 7.7, 0.194, 0.073, 1.85, 3.34, 1.19),
            (71.5, 7.7, 0.200, 0.077, 1.97, 3.14, 0.59)],
    "Groucho": [(73.1, 9.5, 0.244, 0.092, 2.19, 2.77, 2.04),
                (71.9, 9.0, 0.249, 0.095, 2.24, 2.62, 1.02),
                (74.5, 9.4, 0.285, 0.114, 2.57, 2.65, 2.41)],
    "Harpo": [(66.8, 12.4, 0.181, 0.084, 1.85, 3.83, 4.02),
              (65.1, 13.2, 0.208, 0.095, 1.94, 3.98, 5.27),
              (69.8, 12.3, 0.226, 0.111, 2.29, 3.76, 4.69)],
    "Zeppo": [(52.3, 12.2, 0.171, 0.053, 0.89, 1.48, 7.16),
              (51.7, 4.2, 0.158, 0.043, 0.70, 0.25, 1.36),
              (56.1, 5.7, 0.204, 0.058, 1.01, 0.34, 4.50)],
}

#: Table 6-1: the "RMS" error the thesis prints for each of its three models, and
#: Table 6-2: the dominant pole |z| of the system (6-1) and of models #1..#3.
CH6_TABLE_6_1_ERROR = 6.16e-3
CH6_POLES = (0.992, 1.008, 0.992, 0.976)
#: Section 6.2.2 (Fig. 6-2): training RMS (rad) of Gamma_1 (road view) and Gamma_2 (own past steering).
CH6_GAMMA_RMS = (9.70e-3, 0.71e-3)
#: Eq 6-6: Gamma_2's coefficients on delta(k), delta(k-1), delta(k-2).
CH6_GAMMA2_COEF = (0.9997, 0.6647, -0.6655)

#: Chapter 7's headline counts: (correct, total) as the thesis reports them.
CH7_COUNTS = {
    "sigma (Tables 7-1..7-3)": (36, 36),
    "Bayes, zeta (Tables 7-4..7-6)": (27, 36),
    "Bayes, share of vectors": (23, 36),
    "spectral (Tables 7-7..7-9)": (21, 36),
    "one-sided (Tables 7-17..7-19)": (32, 36),
    "tasks, sigma (Tables 7-10, 7-11)": (12, 12),
    "tasks, Bayes (Tables 7-12, 7-13)": (8, 12),
    "drift, sigma (Table 7-14a)": (5, 6),
    "drift, Bayes (Table 7-14b)": (1, 6),
    "Navlab, sigma (Table 7-15)": (7, 7),
    "Navlab, Bayes (Table 7-16)": (5, 7),
}
#: Delta_sigma of eq 7-36 (section 7.3.3).
CH7_DELTA_SIGMA = {"preprocessed (7-6)": 0.345, "G, kappa = 1": 0.276, "G, kappa1 = 2 kappa2 = 16": 0.016}
#: Groucho's mean speed on his first and fourth practice runs (section 7.1.6), mi/h.
CH7_DRIFT_SPEEDS = (65.9, 71.9)
#: The smallest and largest sigma_s of Tables 7-7..7-9 (spectral similarity).
CH7_SIGMA_S_RANGE = (0.481, 0.731)
#: The worked example of the one-sided measure (eqs 7-28..7-33): P11, P12, P21, P22,
#: sigma~(lambda1, O2), sigma~(lambda2, O1).
CH7_ONE_SIDED_EXAMPLE = (0.543, 0.466, 0.643, 0.722, 1.185, 0.644)
#: Fig. 7-7: Delta_sigma levels off with n_s and declines from this n_s to the next.
CH7_PEAK_STATES = 9

#: Table 3-2: test RMS x 1e-3, mean (std); None where the thesis has no entry (Fq on A and C).
TABLE_3_2 = {
    "A": {"Ck": (42.1, 4.2), "Fk": (127.1, 37.3), "Cq": (94.5, 6.2), "Fq": None},
    "B": {"Ck": (7.4, 2.0), "Fk": (12.4, 3.2), "Cq": (14.5, 4.0), "Fq": (65.0, 18.2)},
    "C": {"Ck": (15.6, 1.5), "Fk": (20.7, 4.8), "Cq": (29.9, 2.0), "Fq": None},
    "D": {"Ck": (4.6, 0.6), "Fk": (10.2, 4.0), "Cq": (9.4, 2.7), "Fq": (16.7, 2.2)},
    "E": {"Ck": (42.0, 5.9), "Fk": (60.5, 3.1), "Cq": (72.6, 16.3), "Fq": (90.3, 8.3)},
}

#: Table 4-1: per run, the input space n_x = n_u and n_r of its models and n_h, the hidden
#: units of its final Cq model.
TABLE_4_1 = {"Larry": {"run": "X^(1,2)", "n_x": 3, "n_r": 10, "n_h": 12, "figure": "4-1"},
             "Moe": {"run": "X^(3,1)", "n_x": 3, "n_r": 10, "n_h": 14, "figure": "4-2"},
             "Groucho": {"run": "X^(4,1)", "n_x": 6, "n_r": 10, "n_h": 19, "figure": "4-3"},
             "Harpo": {"run": "X^(5,2)", "n_x": 5, "n_r": 10, "n_h": 9, "figure": "4-4"}}
#: Section 4.3.2 / Fig. 4-17: Groucho's Cq needs about this many hidden units and epochs to reach
#: the test RMS of his linear Ck model; Fig. 4-16: linear Ck is near its final RMS after this share
#: of one epoch.
CH4_CQ_UNITS, CH4_CQ_EPOCHS, CH4_CK_EPOCH_SHARE = 12, 11_000, 1 / 3
#: Eq 4-6: eigenvalue ratios of Groucho's input vectors, |s2/s1| and the bound on |s_i/s1|, i >= 3.
CH4_EIG_RATIOS = (0.44, 0.05)
#: Section 4.1.4: Harpo's Cq model loses the road within this many seconds on road #5.
CH4_HARPO_CQ_LOST_S = 5.0
#: Fig. 4-18: the widest input space the thesis tried, {x^20, u^20, z^10} (Harpo's models).
CH4_WIDE_K, CH4_WIDE_SUBJECT = 20, "Harpo"

#: Table 5-2: per run, v_min (mi/h), eps_s and the priors modified (eq 5-25: A2, A3; eq 5-26: A1, A4).
TABLE_5_2 = {"Larry": (50, 0.010, "5-25"), "Moe": (45, 0.005, "5-26"), "Groucho": (40, 0.005, "5-26"),
             "Harpo": (40, 0.005, "5-26")}
#: Section 5.1.5: rule 5-27 fires about this often per 20 km test run.
CH5_VMIN_PER_20KM = 1.0
#: Section 5.3.1: the largest curve completion-time difference (Harpo's), in % and s; Larry's and
#: Groucho's are below 0.5 %; the model's first brake relative to the human's (s, > 0: later).
CH5_CURVE_MAX_DIFF = (2.5, 0.34)
CH5_CURVE_SMALL_DIFF = 0.5
CH5_BRAKE_ONSET = {"Larry": 0.5, "Moe": -0.5, "Groucho": 0.25, "Harpo": 1.0}

# Chapter 8: human-to-model similarity sigma (eq 6-15) under the encoding of eq 8-1, each
# subject's run against the model's drive over test road #5.
#: Table 8-1: subject -> {"xu": all five signals, "u": delta and phi only} -> model -> sigma.
#: "priors" is the hybrid model with uniform lambda_i (eqs 8-3/8-4, rule 5-27 enforced); None
#: where the table's entry is 0 because the model was unstable over road #5 (its footnote d).
TABLE_8_1 = {
    "Larry": {"xu": {"Cq": 0.100, "Ck": 0.161, "priors": None, "hybrid": 0.450},
              "u": {"Cq": 0.128, "Ck": 0.432, "priors": None, "hybrid": 0.657}},
    "Moe": {"xu": {"Cq": 0.087, "Ck": 0.088, "priors": 0.046, "hybrid": 0.555},
            "u": {"Cq": 0.117, "Ck": 0.146, "priors": 0.187, "hybrid": 0.594}},
    "Groucho": {"xu": {"Cq": 0.101, "Ck": 0.096, "priors": 0.014, "hybrid": 0.457},
                "u": {"Cq": 0.319, "Ck": 0.172, "priors": 0.132, "hybrid": 0.561}},
    "Harpo": {"xu": {"Cq": None, "Ck": 0.003, "priors": 0.012, "hybrid": 0.578},
              "u": {"Cq": None, "Ck": 0.003, "priors": 0.024, "hybrid": 0.609}},
}
#: Table 8-2: rows the hybrid models of Larry, Moe, Groucho, Harpo; columns the humans in the same order.
TABLE_8_2 = ((0.450, 0.329, 0.315, 0.069), (0.126, 0.555, 0.338, 0.217), (0.152, 0.377, 0.457, 0.206),
             (0.013, 0.134, 0.127, 0.578))
#: Table 8-3: the same for the Ck models.
TABLE_8_3 = ((0.161, 0.166, 0.118, 0.157), (0.056, 0.088, 0.063, 0.041), (0.056, 0.066, 0.096, 0.040),
             (0.006, 0.008, 0.012, 0.003))
#: Section 8.3 (Fig. 8-3): the k of {x^k, u^k, z^10} at which every subject's d(X, Gamma_k) is smallest.
CH8_BEST_K = 3
#: Fig. 8-3 stops at this k (footnote 1 of section 8.3: VQ distortion grows with the dimension).
CH8_MAX_K = 6

#: Table 2-1, simulated against real driving: each category's rating (simulated, real), as printed.
TABLE_2_1 = {"Safety": ("High", "Low"), "Prior experience": ("Medium", "High"),
             "Control difficulty": ("High", "Low"), "Control strategy variations": ("High", "Medium")}
