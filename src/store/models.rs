//! The grasp-model cache (the core learns models; the harness keeps them on disk): a model is learned once per input (object and gripper files,
//! learning settings, crate version, [`ALGORITHM_REVISION`]) and kept under
//! `results/grasp-models/`, its graspability map under `results/grasp-maps/`.

use crate::base::{write_bytes_atomically, Layout, Result};
use crate::grasp::learn::{graspability_map, learn, LearnSettings};
use crate::grasp::model::{GraspModel, MapRow, ALGORITHM_REVISION};
use crate::grasp::object::GraspObject;
use crate::store::schema::{to_frame, Columns};

crate::row_columns! {
    for MapRow { x: f64, y: f64, z: f64, roll: f64, pitch: f64, yaw: f64, grade: f64, success: bool, verdict: String }
}

/// A grasp model with its map, from the cache or freshly learned.
pub struct Learned {
    /// The object.
    pub object: GraspObject,
    /// The model.
    pub model: GraspModel,
    /// Its graspability map.
    pub map: Vec<MapRow>,
    /// Whether the cache was used.
    pub cached: bool,
}

/// The cache key of an object's model: object and gripper files, settings, crate version and
/// [`ALGORITHM_REVISION`].
pub fn input_key(obj: &GraspObject, settings: &LearnSettings) -> Result<String, serde_json::Error> {
    let text = format!("{}\n{}\n{}\n{}", obj.source, serde_json::to_string(settings)?, env!("CARGO_PKG_VERSION"), ALGORITHM_REVISION);
    Ok(format!("{:016x}", crate::base::seed::fnv1a(text.as_bytes())))
}

/// Loads the cached model of `name` (and, with `need_map`, its map) when its inputs are
/// unchanged, else builds map and model and saves both (temp file + rename). Without
/// `need_map` a cached model comes back with an empty map (the planners need none).
pub fn load_or_learn(layout: &Layout, name: &str, force: bool, need_map: bool) -> Result<Learned> {
    load_or_learn_with(layout, name, &LearnSettings::default(), force, need_map)
}

/// [`load_or_learn`] with `settings`: a model learned at a success grade other than the
/// default is cached beside the default's (`<name>@grade-<g>.json`), so neither evicts the
/// other. The map does not depend on the settings and is shared.
pub fn load_or_learn_with(layout: &Layout, name: &str, settings: &LearnSettings, force: bool, need_map: bool) -> Result<Learned> {
    let object = GraspObject::load(layout, name)?;
    let key = input_key(&object, settings)?;
    let default_grade = settings.success_grade == crate::grasp::quality::SUCCESS_GRADE;
    let model_path = if default_grade { layout.grasp_model(name) } else { layout.grasp_model(&format!("{name}@grade-{}", settings.success_grade)) };
    let map_path = layout.grasp_map(name);
    let cached: Option<GraspModel> = std::fs::read_to_string(&model_path).ok().and_then(|t| serde_json::from_str(&t).ok());
    if let Some(m) = cached.filter(|m| m.input_key == key && !force && map_path.exists()) {
        if !need_map {
            return Ok(Learned { object, model: m, map: Vec::new(), cached: true });
        }
        if let Ok(map) = crate::store::read_parquet(&map_path).and_then(|df| Ok(MapRow::from_frame(&df)?)) {
            return Ok(Learned { object, model: m, map, cached: true });
        }
    }
    let map_key = format!("{}:{}", env!("CARGO_PKG_VERSION"), ALGORITHM_REVISION);
    // A map built from the same object by the same algorithm is reused (grading every pose
    // is a large share of the learning time); only the model is refitted.
    let reusable = !force
        && crate::store::read_parquet_metadata(&map_path)
            .is_ok_and(|m| m.get("reachgrasp.object") == Some(&object.source) && m.get("reachgrasp.map_key") == Some(&map_key));
    let map = match reusable.then(|| crate::store::read_parquet(&map_path).and_then(|df| Ok(MapRow::from_frame(&df)?))) {
        Some(Ok(map)) => map,
        _ => {
            let map = graspability_map(&object);
            let meta = std::collections::BTreeMap::from([
                ("reachgrasp.version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
                ("reachgrasp.object".to_string(), object.source.clone()),
                ("reachgrasp.map_key".to_string(), map_key),
            ]);
            crate::store::write_parquet(&map_path, &mut to_frame(&map)?, &meta)?;
            map
        }
    };
    let model = learn(&object, &map, settings, key);
    let json = serde_json::to_string_pretty(&model)?;
    write_bytes_atomically(&model_path, json.as_bytes())?;
    Ok(Learned { object, model, map, cached: false })
}
