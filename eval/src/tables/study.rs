//! The study's published numbers: Table 1 (J/L/V per method group and domain) and the ten
//! fixed contrasts of Table 3, shown beside ours when a run is comparable.

/// One row of the study's Table 1.
#[derive(Clone, Copy, Debug)]
pub struct StudyRow {
    /// Our group name.
    pub group: &'static str,
    /// The study's label.
    pub label: &'static str,
    /// Policies in the group.
    pub n: usize,
    /// J/L/V (%) per domain (ID, geometry, physics, combined).
    pub jlv: [[f64; 3]; 4],
}

const fn row(group: &'static str, label: &'static str, n: usize, jlv: [[f64; 3]; 4]) -> StudyRow {
    StudyRow {
        group,
        label,
        n,
        jlv,
    }
}

/// The study's Table 1.
pub const STUDY_TABLE1: [StudyRow; 14] = [
    row(
        "wm-bc-v",
        "WM-BC V",
        3,
        [
            [27.8, 56.7, 28.9],
            [5.6, 21.1, 15.6],
            [14.4, 38.9, 34.4],
            [4.4, 11.1, 11.1],
        ],
    ),
    row(
        "wm-bc-vt",
        "WM-BC VT",
        3,
        [
            [23.3, 45.6, 35.6],
            [7.8, 31.1, 32.2],
            [6.7, 25.6, 40.0],
            [4.4, 15.6, 32.2],
        ],
    ),
    row(
        "wm-rl-v",
        "WM-RL V",
        3,
        [
            [20.0, 76.7, 75.6],
            [23.3, 54.4, 50.0],
            [1.1, 80.0, 97.8],
            [1.1, 47.8, 76.7],
        ],
    ),
    row(
        "wm-rl-vt",
        "WM-RL VT",
        3,
        [
            [27.8, 83.3, 57.8],
            [18.9, 70.0, 66.7],
            [1.1, 50.0, 85.6],
            [0.0, 45.6, 93.3],
        ],
    ),
    row(
        "bc-v",
        "BC V",
        3,
        [
            [15.6, 56.7, 57.8],
            [5.6, 11.1, 27.8],
            [2.2, 13.3, 63.3],
            [1.1, 8.9, 42.2],
        ],
    ),
    row(
        "bc-vt",
        "BC VT",
        3,
        [
            [15.6, 46.7, 41.1],
            [11.1, 26.7, 17.8],
            [6.7, 45.6, 53.3],
            [4.4, 16.7, 28.9],
        ],
    ),
    row(
        "iql-v",
        "IQL V",
        3,
        [
            [27.8, 72.2, 54.4],
            [15.6, 42.2, 34.4],
            [15.6, 36.7, 60.0],
            [5.6, 31.1, 51.1],
        ],
    ),
    row(
        "iql-vt",
        "IQL VT",
        3,
        [
            [35.6, 82.2, 56.7],
            [33.3, 72.2, 41.1],
            [17.8, 61.1, 63.3],
            [13.3, 61.1, 52.2],
        ],
    ),
    row(
        "script",
        "Script",
        1,
        [
            [16.7, 73.3, 56.7],
            [23.3, 76.7, 53.3],
            [6.7, 90.0, 83.3],
            [3.3, 53.3, 50.0],
        ],
    ),
    row(
        "ffb",
        "FFB",
        1,
        [
            [73.3, 100.0, 26.7],
            [56.7, 100.0, 43.3],
            [60.0, 96.7, 40.0],
            [56.7, 83.3, 40.0],
        ],
    ),
    row(
        "model-guard",
        "Model+guard",
        3,
        [
            [93.3, 100.0, 6.7],
            [73.3, 100.0, 26.7],
            [55.6, 67.8, 38.9],
            [53.3, 56.7, 38.9],
        ],
    ),
    row(
        "model",
        "Model",
        3,
        [
            [93.3, 100.0, 6.7],
            [73.3, 100.0, 26.7],
            [55.6, 67.8, 38.9],
            [53.3, 56.7, 38.9],
        ],
    ),
    row(
        "reactive-guard",
        "Reactive+guard",
        1,
        [
            [73.3, 100.0, 26.7],
            [56.7, 100.0, 43.3],
            [60.0, 96.7, 40.0],
            [70.0, 93.3, 26.7],
        ],
    ),
    row(
        "reactive",
        "Reactive",
        1,
        [
            [73.3, 100.0, 26.7],
            [56.7, 100.0, 43.3],
            [60.0, 96.7, 40.0],
            [70.0, 93.3, 26.7],
        ],
    ),
];

/// One of the study's fixed contrasts (Table 3), in percentage points.
#[derive(Clone, Copy, Debug)]
pub struct StudyContrast {
    /// Minuend group.
    pub a: &'static str,
    /// Subtrahend group.
    pub b: &'static str,
    /// The study's label.
    pub label: &'static str,
    /// ID (point, lo, hi).
    pub id: [f64; 3],
    /// Pooled (point, lo, hi).
    pub pooled: [f64; 3],
}

const fn contrast_row(
    a: &'static str,
    b: &'static str,
    label: &'static str,
    id: [f64; 3],
    pooled: [f64; 3],
) -> StudyContrast {
    StudyContrast {
        a,
        b,
        label,
        id,
        pooled,
    }
}

/// The study's ten fixed contrasts (Table 3).
pub const STUDY_CONTRASTS: [StudyContrast; 10] = [
    contrast_row(
        "wm-rl-vt",
        "wm-rl-v",
        "WM-RL VT − V",
        [7.8, 1.1, 14.4],
        [0.6, -2.5, 3.6],
    ),
    contrast_row(
        "iql-vt",
        "iql-v",
        "IQL VT − V",
        [7.8, -2.2, 17.8],
        [8.9, 4.7, 13.3],
    ),
    contrast_row(
        "wm-rl-vt",
        "iql-vt",
        "WM-RL VT − IQL VT",
        [-7.8, -22.2, 5.6],
        [-13.1, -18.9, -7.8],
    ),
    contrast_row(
        "model-guard",
        "reactive-guard",
        "Model+G − Reactive+G",
        [20.0, 6.7, 33.4],
        [3.9, -4.5, 11.7],
    ),
    contrast_row(
        "model-guard",
        "model",
        "Model+G − Model",
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
    ),
    contrast_row(
        "reactive-guard",
        "reactive",
        "Reactive+G − Reactive",
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
    ),
    contrast_row(
        "model-guard",
        "ffb",
        "Model+G − FFB",
        [20.0, 6.7, 33.4],
        [7.2, -0.3, 15.0],
    ),
    contrast_row(
        "wm-rl-v",
        "wm-bc-v",
        "WM-RL V − WM-BC V",
        [-7.8, -20.0, 5.6],
        [-1.7, -6.4, 3.3],
    ),
    contrast_row(
        "wm-rl-vt",
        "wm-bc-vt",
        "WM-RL VT − WM-BC VT",
        [4.4, -13.3, 20.0],
        [1.4, -3.9, 6.4],
    ),
    contrast_row(
        "wm-bc-vt",
        "bc-vt",
        "WM-BC VT − BC VT",
        [7.8, -4.4, 22.2],
        [1.1, -3.1, 5.6],
    ),
];
