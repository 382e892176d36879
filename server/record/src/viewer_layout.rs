//! The viewer's layout (the recording's blueprint store), logged as Rerun's blueprint
//! archetypes from a small tree of containers and views.
//!
//! Why not `rerun::blueprint::Blueprint`: its `send` builds the messages on a memory
//! recording stream (re_sdk 0.36, `RecordingStreamBuilder::memory`) whose sink holds a strong
//! handle to that same stream. The stream can never shut down, so every call leaves its two
//! threads (`RecordingStream::batcher_to_sink`, `ChunkBatcher::cmds_to_chunks`) running for
//! the life of the process: two threads per recorded run in a server. Here the messages are
//! collected by a callback sink, which holds no handle to its stream, so the stream and its
//! threads end when it is dropped.

use rerun::blueprint::components::{
    ColumnShare, ContainerKind, IncludedContent, PlaybackSpeed, QueryExpression, RootContainer,
    TimelineName, ViewClass,
};
use rerun::blueprint::datatypes::VisualizerComponentMapping;
use rerun::blueprint::Visualizer;
use rerun::components::Name;
use rerun::external::re_log_types::{BlueprintActivationCommand, RecordingId};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ActiveVisualizers, ContainerBlueprint, TimePanelBlueprint, ViewBlueprint, ViewContents,
    ViewportBlueprint, VisualizerInstruction,
};
use rerun::log::LogMsg;
use rerun::sink::{CallbackSink, LogSink};
use rerun::{
    ApplicationId, EntityPath, RecordingStream, RecordingStreamBuilder, RecordingStreamResult,
};
use std::sync::{Arc, Mutex};
use uuid::Uuid;

/// One view: its class (`"3D"`, `"TimeSeries"`, `"TextLog"`), title, origin, contents
/// (query expressions) and visualizer overrides per entity.
pub struct View {
    class: &'static str,
    name: String,
    origin: String,
    contents: Vec<String>,
    overrides: Vec<(String, Visualizer)>,
}

impl View {
    pub fn new(class: &'static str, name: impl Into<String>) -> View {
        View {
            class,
            name: name.into(),
            origin: "/".into(),
            contents: vec!["$origin/**".into()],
            overrides: Vec::new(),
        }
    }

    pub fn with_origin(mut self, origin: impl Into<String>) -> View {
        self.origin = origin.into();
        self
    }

    pub fn with_contents(mut self, queries: impl IntoIterator<Item = impl Into<String>>) -> View {
        self.contents = queries.into_iter().map(Into::into).collect();
        self
    }

    /// Draws `entity` with `visualizer` (e.g. a mesh taking its vertices from points).
    pub fn with_override(mut self, entity: impl Into<String>, visualizer: Visualizer) -> View {
        self.overrides.push((entity.into(), visualizer));
        self
    }
}

/// A container of views side by side (with column shares) or one above the other.
pub enum Layout {
    Horizontal(Vec<Layout>, Vec<f32>),
    Vertical(Vec<Layout>),
    View(View),
}

impl From<View> for Layout {
    fn from(v: View) -> Layout {
        Layout::View(v)
    }
}

/// The time panel's timeline and playback speed (timeline units per wall second).
pub struct TimePanel {
    pub timeline: &'static str,
    pub playback_speed: f64,
}

/// A layout and its time panel, as sent to a recording.
pub struct ViewerBlueprint {
    pub root: Layout,
    pub time_panel: TimePanel,
}

/// A mesh visualizer whose vertex positions are the points' positions of the same entity.
pub fn mesh_from_points() -> Visualizer {
    Visualizer::new("Mesh3D").with_mappings([VisualizerComponentMapping::new_source_component(
        "Mesh3D:vertex_positions",
        "Points3D:positions",
    )
    .into()])
}

/// Where a layout was logged: its blueprint path, and its id if it is a container.
struct Logged {
    path: String,
    container: Option<Uuid>,
}

/// Logs `layout` and its children.
fn log_layout(bp: &RecordingStream, layout: &Layout) -> RecordingStreamResult<Logged> {
    let (kind, children, shares) = match layout {
        Layout::View(v) => {
            let path = log_view(bp, v)?;
            return Ok(Logged {
                path,
                container: None,
            });
        }
        Layout::Horizontal(c, s) => (ContainerKind::Horizontal, c, Some(s)),
        Layout::Vertical(c) => (ContainerKind::Vertical, c, None),
    };
    let mut paths = Vec::with_capacity(children.len());
    for child in children {
        paths.push(log_layout(bp, child)?.path);
    }
    let mut arch = ContainerBlueprint::new(kind)
        .with_contents(paths.into_iter().map(|p| IncludedContent(p.into())));
    if let Some(shares) = shares {
        arch = arch.with_col_shares(shares.iter().map(|&s| ColumnShare(s.into())));
    }
    let id = Uuid::new_v4();
    let path = format!("container/{id}");
    bp.log(path.as_str(), &arch)?;
    Ok(Logged {
        path,
        container: Some(id),
    })
}

fn log_view(bp: &RecordingStream, v: &View) -> RecordingStreamResult<String> {
    let id = Uuid::new_v4();
    let path = format!("view/{id}");
    let queries = v.contents.iter().map(|q| QueryExpression(q.clone().into()));
    bp.log(format!("{path}/ViewContents"), &ViewContents::new(queries))?;
    let arch = ViewBlueprint::new(ViewClass(v.class.into()))
        .with_display_name(Name(v.name.clone().into()))
        .with_space_origin(v.origin.as_str());
    bp.log(path.as_str(), &arch)?;
    for (entity, visualizer) in &v.overrides {
        let base = ViewContents::blueprint_base_visualizer_path_for_entity(
            id,
            &EntityPath::from(entity.as_str()),
        );
        let instruction = VisualizerInstruction::new(visualizer.visualizer_type.clone())
            .with_component_map(visualizer.mappings.clone());
        let own = base.join(&EntityPath::from_single_string(visualizer.id.0.to_string()));
        bp.log(own, &instruction)?;
        bp.log(base, &ActiveVisualizers::new([visualizer.id]))?;
    }
    Ok(path)
}

/// The blueprint's messages, from its own store's info to the last archetype.
fn blueprint_messages(
    application_id: ApplicationId,
    blueprint: &ViewerBlueprint,
) -> Result<Vec<LogMsg>, String> {
    let text = |e: &dyn std::fmt::Display| format!("the viewer's blueprint: {e}");
    let collected: Arc<Mutex<Vec<LogMsg>>> = Arc::default();
    let sink = {
        let collected = Arc::clone(&collected);
        CallbackSink::new(move |msgs: &[LogMsg]| {
            collected
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .extend_from_slice(msgs);
        })
    };
    let bp = RecordingStreamBuilder::new(application_id)
        .recording_id(RecordingId::random())
        .blueprint()
        .set_sinks(vec![Box::new(sink) as Box<dyn LogSink>])
        .map_err(|e| text(&e))?;
    // The viewer takes blueprint data from this timeline.
    bp.set_time_sequence("blueprint", 0);
    let root = log_layout(&bp, &blueprint.root).map_err(|e| text(&e))?;
    let mut viewport = ViewportBlueprint::new();
    if let Some(id) = root.container {
        viewport = viewport.with_root_container(RootContainer::from(id));
    }
    bp.log("viewport", &viewport).map_err(|e| text(&e))?;
    let panel = TimePanelBlueprint::new()
        .with_timeline(TimelineName(blueprint.time_panel.timeline.into()))
        .with_playback_speed(PlaybackSpeed(blueprint.time_panel.playback_speed.into()));
    bp.log("time_panel", &panel).map_err(|e| text(&e))?;
    bp.flush_blocking().map_err(|e| text(&e))?;
    // The last handle: the stream's threads end here.
    drop(bp);
    let msgs = std::mem::take(&mut *collected.lock().unwrap_or_else(|e| e.into_inner()));
    Ok(msgs)
}

/// Sends `blueprint` to `rec` as its active and default blueprint.
pub fn send_blueprint(rec: &RecordingStream, blueprint: &ViewerBlueprint) -> Result<(), String> {
    let application_id = rec
        .store_info()
        .map(|info| info.application_id().clone())
        .unwrap_or_else(|| ApplicationId::from("shellfrag"));
    let msgs = blueprint_messages(application_id, blueprint)?;
    let Some(blueprint_id) = msgs.first().map(|m| m.store_id().clone()) else {
        return Ok(());
    };
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}
