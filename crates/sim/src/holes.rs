//! Teach-and-repeat target holes: small holes in the board at known positions and depths, and
//! the referee's judgement of a tip path through them (TASKS.md, "Operation"): for each pass
//! over a hole, the tip's distance from the hole's axis at the deepest point of the pass, how
//! deep it went, and whether it touched the rim.

use serde::{Deserialize, Serialize};

/// One target hole.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hole {
    /// Centre x on the board surface, mm.
    pub x_mm: f64,
    /// Centre y on the board surface, mm.
    pub y_mm: f64,
    /// Diameter, mm.
    pub diameter_mm: f64,
    /// Depth below the board surface, mm.
    pub depth_mm: f64,
}

impl Hole {
    /// Horizontal distance of a point from the hole's axis, mm.
    pub fn axis_distance_mm(&self, x_mm: f64, y_mm: f64) -> f64 {
        (x_mm - self.x_mm).hypot(y_mm - self.y_mm)
    }

    /// Whether the board at (x, y) is open (inside the hole).
    pub fn contains(&self, x_mm: f64, y_mm: f64) -> bool {
        self.axis_distance_mm(x_mm, y_mm) < self.diameter_mm / 2.0
    }
}

/// One sample of the tip's path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TipSample {
    /// Time, seconds.
    pub time_s: f64,
    /// Tip position, mm.
    pub tip_mm: [f64; 3],
}

/// How a path is judged against the holes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoleRules {
    /// Radius of the probe at the tip, mm: it touches the rim when its edge reaches it.
    pub probe_radius_mm: f64,
    /// A pass over a hole is the tip being within this distance of the axis, mm...
    pub capture_radius_mm: f64,
    /// ...and below this height, mm.
    pub capture_height_mm: f64,
}

impl Default for HoleRules {
    fn default() -> Self {
        HoleRules {
            probe_radius_mm: 21.0,
            capture_radius_mm: 40.0,
            capture_height_mm: 30.0,
        }
    }
}

/// The referee's finding for one pass of the tip over one hole.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HolePass {
    /// Which hole (index into the layout's holes).
    pub hole: usize,
    /// When the pass started and ended, seconds.
    pub start_s: f64,
    /// End of the pass, seconds.
    pub end_s: f64,
    /// Time of the deepest point, seconds.
    pub deepest_s: f64,
    /// Tip height at the deepest point, mm (negative: inside the hole).
    pub deepest_z_mm: f64,
    /// Horizontal distance from the hole's axis at the deepest point, mm.
    pub distance_to_centre_mm: f64,
    /// The tip went into the hole (below the surface, inside the opening).
    pub entered: bool,
    /// The probe touched the rim or the board around the hole while below the surface.
    pub rim_touched: bool,
}

/// Judges a tip path: one [`HolePass`] per pass over a hole, in time order.
pub fn judge_tip_path(holes: &[Hole], path: &[TipSample], rules: &HoleRules) -> Vec<HolePass> {
    let mut passes = Vec::new();
    for (hi, hole) in holes.iter().enumerate() {
        let mut current: Option<HolePass> = None;
        for s in path {
            let [x, y, z] = s.tip_mm;
            let d = hole.axis_distance_mm(x, y);
            let near = d <= rules.capture_radius_mm && z <= rules.capture_height_mm;
            if near {
                let p = current.get_or_insert(HolePass {
                    hole: hi,
                    start_s: s.time_s,
                    end_s: s.time_s,
                    deepest_s: s.time_s,
                    deepest_z_mm: z,
                    distance_to_centre_mm: d,
                    entered: false,
                    rim_touched: false,
                });
                p.end_s = s.time_s;
                if z < p.deepest_z_mm {
                    p.deepest_z_mm = z;
                    p.deepest_s = s.time_s;
                    p.distance_to_centre_mm = d;
                }
                if z < 0.0 {
                    if d + rules.probe_radius_mm >= hole.diameter_mm / 2.0 {
                        p.rim_touched = true;
                    } else {
                        p.entered = true;
                    }
                }
            } else if let Some(p) = current.take() {
                passes.push(p);
            }
        }
        if let Some(p) = current.take() {
            passes.push(p);
        }
    }
    passes.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    passes
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hole() -> Hole {
        Hole {
            x_mm: 100.0,
            y_mm: 50.0,
            diameter_mm: 14.0,
            depth_mm: 15.0,
        }
    }

    /// A thin 2 mm probe, so that a 14 mm hole has room for it (the defaults model the closed
    /// gripper, 21 mm from its axis to the fingers' outer corners, which needs a wider hole).
    fn thin_probe() -> HoleRules {
        HoleRules {
            probe_radius_mm: 2.0,
            ..HoleRules::default()
        }
    }

    /// Down into (x, y), to depth z, and back up, sampled every 10 ms.
    fn dip(t0: f64, x: f64, y: f64, z_bottom: f64) -> Vec<TipSample> {
        let mut v = Vec::new();
        for i in 0..=100 {
            let f = i as f64 / 100.0;
            let z = 60.0 - (60.0 - z_bottom) * (1.0 - (2.0 * f - 1.0).abs());
            v.push(TipSample {
                time_s: t0 + f,
                tip_mm: [x, y, z],
            });
        }
        v
    }

    #[test]
    fn a_clean_dip_is_measured_at_its_deepest_point() {
        let path = dip(0.0, 101.0, 50.0, -10.0);
        let p = judge_tip_path(&[hole()], &path, &thin_probe());
        assert_eq!(p.len(), 1);
        assert!((p[0].deepest_z_mm + 10.0).abs() < 1e-9);
        assert!((p[0].distance_to_centre_mm - 1.0).abs() < 1e-9);
        assert!((p[0].deepest_s - 0.5).abs() < 1e-9);
        assert!(p[0].entered && !p[0].rim_touched);
    }

    #[test]
    fn an_off_centre_dip_touches_the_rim_and_two_dips_are_two_passes() {
        let mut path = dip(0.0, 106.0, 50.0, -5.0);
        path.extend(dip(2.0, 100.0, 50.0, -3.0));
        let p = judge_tip_path(&[hole()], &path, &thin_probe());
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[0].rim_touched, "6 + 2 mm probe edge past a 7 mm radius");
        assert!(!p[1].rim_touched && p[1].entered);
        // A path that never comes near is no pass at all.
        let far = dip(0.0, 0.0, 0.0, -5.0);
        assert!(judge_tip_path(&[hole()], &far, &thin_probe()).is_empty());
    }

    #[test]
    fn the_default_probe_is_the_closed_gripper_and_touches_a_narrow_rim() {
        // The same centred dip that a thin probe enters cleanly: the gripper's 21 mm corners
        // reach a 14 mm hole's edge.
        let path = dip(0.0, 100.0, 50.0, -3.0);
        let p = judge_tip_path(&[hole()], &path, &HoleRules::default());
        assert_eq!(p.len(), 1);
        assert!(p[0].rim_touched && !p[0].entered);
    }
}
