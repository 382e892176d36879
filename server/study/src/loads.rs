//! The load axis of a sweep: which load is swept, and the grid of its values.

use sim_core::Loading;
use std::str::FromStr;

/// Which load is swept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoadKind {
    Impact,
    Pressure,
    /// The whole shell thrown at a rigid plate, swept in E0/E* as impact is.
    Plate,
}

impl LoadKind {
    /// The name in the sweep file and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            LoadKind::Impact => "impact",
            LoadKind::Pressure => "pressure",
            LoadKind::Plate => "plate",
        }
    }

    /// The loading of a run of this kind at `load` (natural units unless `raw`); a pressure
    /// loading keeps the `pressure_split`, `vent`, `leak_speed` and `escape_fraction` of a
    /// pressure `base`, a
    /// plate loading the gap, stiffness and friction of a plate `base`.
    pub fn loading(self, base: &Loading, raw: bool, load: f64) -> Loading {
        match (self, raw) {
            (LoadKind::Impact, false) => Loading::impact(load),
            (LoadKind::Impact, true) => Loading::Impact {
                velocity: Some(load),
                energy_ratio: None,
            },
            (LoadKind::Plate, raw) => plate_loading(base, raw, load),
            (LoadKind::Pressure, _) => {
                let mut loading = match base {
                    Loading::Pressure { .. } => base.clone(),
                    Loading::Impact { .. } | Loading::Plate { .. } => Loading::pressure(0.0),
                };
                if let Loading::Pressure {
                    pressure,
                    pressure_ratio,
                    ..
                } = &mut loading
                {
                    (*pressure, *pressure_ratio) = match raw {
                        true => (Some(load), None),
                        false => (None, Some(load)),
                    };
                }
                loading
            }
        }
    }

    /// The fields of the run config's `loading` that a sweep of this kind sets per run (the
    /// sweep record leaves them out: they are the swept value, not a setting).
    pub fn swept_fields(self) -> &'static [&'static str] {
        match self {
            LoadKind::Impact => &["velocity", "energy_ratio"],
            LoadKind::Pressure => &["pressure", "pressure_ratio"],
            LoadKind::Plate => &["velocity", "energy_ratio"],
        }
    }
}

/// A plate throw at `load`: the base's plate (gap, contact stiffness, friction) if it has one,
/// else the default plate.
fn plate_loading(base: &Loading, raw: bool, load: f64) -> Loading {
    let mut loading = match base {
        Loading::Plate { .. } => base.clone(),
        _ => Loading::plate(0.0),
    };
    if let Loading::Plate {
        velocity,
        energy_ratio,
        ..
    } = &mut loading
    {
        (*velocity, *energy_ratio) = if raw {
            (Some(load), None)
        } else {
            (None, Some(load))
        };
    }
    loading
}

impl FromStr for LoadKind {
    type Err = String;
    fn from_str(s: &str) -> Result<LoadKind, String> {
        match s {
            "impact" => Ok(LoadKind::Impact),
            "pressure" => Ok(LoadKind::Pressure),
            "plate" => Ok(LoadKind::Plate),
            _ => Err(format!(
                "must be `impact`, `pressure` or `plate`, got `{s}`"
            )),
        }
    }
}

/// Whether runs of this kind (as a sweep CSV names it) are analysed as impact's: an energy axis
/// E0/E* and a continuous transition (impact and plate), not pressure's abrupt one.
pub fn analysed_like_impact(kind: &str) -> bool {
    matches!(kind, "impact" | "plate")
}

/// A computed load rounded to 12 significant digits, so that CSV round trips are exact (the
/// resume key is the bits of the load).
pub fn round_load(x: f64) -> f64 {
    format!("{x:.12e}").parse().expect("formatted float")
}

/// The loads of `a:b:n` (n values from a to b, evenly spaced, rounded by [`round_load`]) or of
/// a list `a,b,c`; every load finite and >= 0. An error quotes the text and says what is wrong.
pub fn parse_loads(s: &str) -> Result<Vec<f64>, String> {
    let bad = |m: &str| format!("`{s}`: {m}");
    let v: Vec<f64> = if s.contains(':') {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("expected a:b:n"));
        }
        let a: f64 = parts[0]
            .trim()
            .parse()
            .map_err(|_| bad("a is not a number"))?;
        let b: f64 = parts[1]
            .trim()
            .parse()
            .map_err(|_| bad("b is not a number"))?;
        let n: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| bad("n is not a count"))?;
        if n == 0 {
            return Err(bad("n must be >= 1"));
        }
        if n == 1 {
            vec![a]
        } else {
            (0..n)
                .map(|k| round_load(a + (b - a) * k as f64 / (n - 1) as f64))
                .collect()
        }
    } else {
        s.split(',')
            .map(|t| t.trim().parse::<f64>().map_err(|_| bad("not a number")))
            .collect::<Result<_, _>>()?
    };
    if v.iter().any(|x| !x.is_finite() || *x < 0.0) {
        return Err(bad("loads must be finite and >= 0"));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_and_kinds_parse() {
        assert_eq!(parse_loads("1:2:3").unwrap(), vec![1.0, 1.5, 2.0]);
        assert_eq!(parse_loads("0.5, 1").unwrap(), vec![0.5, 1.0]);
        assert!(parse_loads("1:2").is_err());
        assert_eq!(
            parse_loads("-1").unwrap_err(),
            "`-1`: loads must be finite and >= 0"
        );
        assert_eq!("pressure".parse::<LoadKind>(), Ok(LoadKind::Pressure));
        assert_eq!("plate".parse::<LoadKind>(), Ok(LoadKind::Plate));
        assert!("crush".parse::<LoadKind>().is_err());
        assert!(analysed_like_impact("plate") && !analysed_like_impact("pressure"));
    }
}
