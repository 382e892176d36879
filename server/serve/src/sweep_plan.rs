//! What a sweep runs, from the body of `POST /api/sweeps`: a base config, the swept field, its
//! values and the seeds. Every point's config is built and checked against the server's
//! limits before the sweep starts, so a sweep that cannot run is refused whole (422) rather
//! than failing run by run.

use serde::{Deserialize, Serialize};
use serde_json::Value;
use shellfrag_files::config::{load_product_config, ConfigLoadError, Limits};
use shellfrag_study::loads::LoadKind;
use sim_core::config::{format_number, schema};
use sim_core::RunConfig;

/// The keys a sweep's body may have.
const KEYS: &[&str] = &["base", "field", "values", "seeds", "replay_frames"];

/// A sweep as asked for (sweep.json keeps it as it is).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepPlan {
    /// The run config every point starts from (as given: the server's defaults fill the rest).
    pub base: Value,
    /// The swept field: a top-level numeric field (`nodes`, `breaking_strain`, `damping`,
    /// `thickness`, ...) or a load, `loading.energy_ratio` (`velocity`, `pressure_ratio`,
    /// `pressure`).
    pub field: String,
    pub values: Vec<f64>,
    pub seeds: Vec<u64>,
    /// Whether the runs store frames for their replay (off by default).
    pub replay_frames: bool,
}

/// Why a sweep was refused: the status (400 for a body of the wrong shape, 422 for values the
/// server will not run), the field and the message.
#[derive(Debug, PartialEq)]
pub struct PlanError {
    pub malformed: bool,
    pub field: String,
    pub message: String,
}

fn refused(field: &str, message: String) -> PlanError {
    PlanError {
        malformed: false,
        field: field.into(),
        message,
    }
}

fn malformed(field: &str, message: String) -> PlanError {
    PlanError {
        malformed: true,
        field: field.into(),
        message,
    }
}

impl SweepPlan {
    /// Reads and checks a body: its shape, the field, the values and seeds, and every point's
    /// config against `limits`; at most `max_runs` points (values x seeds).
    pub fn parse(text: &str, limits: &Limits, max_runs: usize) -> Result<SweepPlan, PlanError> {
        let body: Value = shellfrag_files::strict_json::parse(text)
            .map_err(|e| malformed("sweep", format!("not valid JSON: {e}")))?;
        let Some(object) = body.as_object() else {
            return Err(malformed("sweep", "must be a JSON object".into()));
        };
        if let Some(unknown) = object.keys().find(|k| !KEYS.contains(&k.as_str())) {
            return Err(refused(
                unknown,
                format!("unknown field, expected one of {}", KEYS.join(", ")),
            ));
        }
        let base = object
            .get("base")
            .cloned()
            .unwrap_or(Value::Object(Default::default()));
        if !base.is_object() {
            return Err(malformed(
                "base",
                "must be a run config (a JSON object)".into(),
            ));
        }
        let field = match object.get("field") {
            Some(Value::String(f)) => f.clone(),
            Some(_) => return Err(malformed("field", "must be a string".into())),
            None => return Err(refused("field", "missing: the field to sweep".into())),
        };
        let plan = SweepPlan {
            base,
            values: numbers(object.get("values"))?,
            seeds: seeds(object.get("seeds"))?,
            replay_frames: match object.get("replay_frames") {
                None => false,
                Some(Value::Bool(b)) => *b,
                Some(_) => return Err(malformed("replay_frames", "must be true or false".into())),
            },
            field,
        };
        plan.check(limits, max_runs)?;
        Ok(plan)
    }

    /// The field, the counts, and every point's config (one seed stands for all: the seed
    /// changes neither ranges nor cost).
    fn check(&self, limits: &Limits, max_runs: usize) -> Result<(), PlanError> {
        check_field(&self.field)?;
        let runs = self.values.len() * self.seeds.len();
        if runs > max_runs {
            return Err(refused(
                "values",
                format!(
                    "this sweep has {runs} runs ({} values x {} seeds), more than the limit of {max_runs} (--max-sweep-runs)",
                    self.values.len(),
                    self.seeds.len()
                ),
            ));
        }
        for &v in &self.values {
            self.point_config(v, self.seeds[0], limits).map_err(|e| {
                let field = match e.field() {
                    f if f == self.field || f == "--set" => "values".to_string(),
                    f => format!("base.{f}"),
                };
                let status = refused(
                    &field,
                    format!("at {} = {}: {}", self.field, format_number(v), e.message()),
                );
                PlanError {
                    malformed: e.is_malformed() && field != "values",
                    ..status
                }
            })?;
        }
        self.load_kind().map(|_| ())
    }

    /// The config of the point (`value`, `seed`): the base with the value put in the field.
    pub fn point_config(
        &self,
        value: f64,
        seed: u64,
        limits: &Limits,
    ) -> Result<RunConfig, ConfigLoadError> {
        let text = self.base.to_string();
        let sets = [
            format!("{}={}", self.field, number_text(value)),
            format!("seed={seed}"),
        ];
        load_product_config(&text, &sets, limits)
    }

    /// The load this sweep is over, if the field is a load: the analysis (x_c, exponents) is
    /// only for those. A field of another loading kind than the base's is refused.
    pub fn load_kind(&self) -> Result<Option<LoadKind>, PlanError> {
        let Some(name) = self.field.strip_prefix("loading.") else {
            return Ok(None);
        };
        let cfg = self
            .point_config(self.values[0], self.seeds[0], &Limits::default())
            .map_err(|e| refused("field", e.to_string()))?;
        let kind: LoadKind = match &cfg.loading {
            sim_core::Loading::Impact { .. } => LoadKind::Impact,
            sim_core::Loading::Pressure { .. } => LoadKind::Pressure,
            sim_core::Loading::Plate { .. } => LoadKind::Plate,
        };
        Ok(kind.swept_fields().contains(&name).then_some(kind))
    }
}

/// An integer value as an integer (`nodes=500`, not `500.0`, which `nodes` refuses).
fn number_text(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 9e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:e}")
    }
}

/// Whether `field` is a number of the run config: a top-level field whose schema type is a
/// number or an integer (not `seed`: the seeds are given apart), or a numeric field of a
/// loading kind (`loading.X`).
fn check_field(field: &str) -> Result<(), PlanError> {
    let schema = schema();
    let numeric = |prop: &Value| {
        let types: Vec<&str> = match &prop["type"] {
            Value::String(t) => vec![t.as_str()],
            Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
            _ => Vec::new(),
        };
        types.iter().any(|t| matches!(*t, "number" | "integer"))
    };
    let ok = match field.strip_prefix("loading.") {
        Some(name) => schema["properties"]["loading"]["oneOf"]
            .as_array()
            .is_some_and(|vs| vs.iter().any(|v| numeric(&v["properties"][name]))),
        None => field != "seed" && numeric(&schema["properties"][field]),
    };
    match ok {
        true => Ok(()),
        false if field == "seed" => Err(refused(
            "field",
            "the seeds are given by `seeds`; sweep another field".into(),
        )),
        false => Err(refused(
            "field",
            format!(
                "`{field}` is not a numeric field of the run config (e.g. nodes, breaking_strain, damping, thickness, loading.energy_ratio, loading.pressure_ratio; GET /api/schema lists them)"
            ),
        )),
    }
}

/// The `values`: a non-empty list of distinct numbers.
fn numbers(v: Option<&Value>) -> Result<Vec<f64>, PlanError> {
    distinct_list(v, "values", "numbers", Value::as_f64, |x| format_number(*x))
}

/// The `seeds`: a non-empty list of distinct integers >= 0.
fn seeds(v: Option<&Value>) -> Result<Vec<u64>, PlanError> {
    distinct_list(v, "seeds", "integers >= 0", Value::as_u64, u64::to_string)
}

/// A non-empty list under `field` of distinct items, each read by `item` (`what` they must
/// be, `show` one in a message).
fn distinct_list<T: PartialEq>(
    v: Option<&Value>,
    field: &str,
    what: &str,
    item: fn(&Value) -> Option<T>,
    show: fn(&T) -> String,
) -> Result<Vec<T>, PlanError> {
    let list = v
        .and_then(Value::as_array)
        .ok_or_else(|| malformed(field, format!("must be a list of {what}")))?;
    if list.is_empty() {
        return Err(refused(field, "must not be empty".into()));
    }
    let mut out: Vec<T> = Vec::with_capacity(list.len());
    for x in list {
        let t = item(x).ok_or_else(|| malformed(field, format!("must be {what}, got {x}")))?;
        if out.contains(&t) {
            return Err(refused(field, format!("{} is given twice", show(&t))));
        }
        out.push(t);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(body: &str) -> Result<SweepPlan, PlanError> {
        let limits = Limits {
            max_nodes: Some(2000),
            ..Limits::default()
        };
        SweepPlan::parse(body, &limits, 20)
    }

    #[test]
    fn a_load_sweep_is_analysed_and_a_nodes_sweep_is_not() {
        let p = parse(
            r#"{"field": "loading.energy_ratio", "values": [0.1, 0.2], "seeds": [1], "base": {"nodes": 500}}"#,
        )
        .unwrap();
        assert_eq!(p.load_kind(), Ok(Some(LoadKind::Impact)));
        let c = p.point_config(0.2, 3, &Limits::default()).unwrap();
        assert_eq!(
            (c.seed, c.loading.clone()),
            (3, sim_core::Loading::impact(0.2))
        );
        let p = parse(r#"{"field": "nodes", "values": [300, 500], "seeds": [1, 2]}"#).unwrap();
        assert_eq!(p.load_kind(), Ok(None));
        assert_eq!(
            p.point_config(500.0, 2, &Limits::default()).unwrap().nodes,
            500
        );
    }

    #[test]
    fn bad_sweeps_name_their_field() {
        let field = |body: &str| parse(body).unwrap_err().field;
        assert_eq!(
            field(r#"{"field": "nodes", "values": [], "seeds": [1]}"#),
            "values"
        );
        assert_eq!(
            field(r#"{"field": "nodes", "values": [300], "seeds": []}"#),
            "seeds"
        );
        assert_eq!(
            field(r#"{"field": "colour", "values": [1], "seeds": [1]}"#),
            "field"
        );
        assert_eq!(
            field(r#"{"field": "seed", "values": [1], "seeds": [1]}"#),
            "field"
        );
        assert_eq!(
            field(r#"{"field": "nodes", "values": [1], "seeds": [1], "x": 1}"#),
            "x"
        );
        let e = parse(r#"{"field": "nodes", "values": [300, 5000], "seeds": [1]}"#).unwrap_err();
        assert_eq!(e.field, "values");
        assert!(
            e.message.contains("at nodes = 5000") && !e.malformed,
            "{e:?}"
        );
        let e =
            parse(r#"{"field": "nodes", "values": [300], "seeds": [1], "base": {"damping": -1}}"#)
                .unwrap_err();
        assert_eq!(e.field, "base.damping");
        let e = parse(r#"{"field": "nodes", "values": [1, 2, 3, 4, 5, 6, 7], "seeds": [1, 2, 3]}"#)
            .unwrap_err();
        assert!(e.message.contains("21 runs"), "{e:?}");
    }
}
