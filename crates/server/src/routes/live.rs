//! `/api/live`: the live view over a WebSocket. The client sends JSON text messages, a
//! `scene` (the model) and then `camera`s; the server answers each camera it renders with a
//! `frame` text message and the JPEG as one binary message. One render runs at a time per
//! connection: cameras that arrive meanwhile replace each other, so the next render is of the
//! latest (stale ones are dropped), and a new scene redraws the last camera. Pictures are what
//! every protection lets a viewer have: a scene asks only that the caller may see its model.

use std::sync::Arc;

use axum::extract::ws::Message;
use axum::extract::State;
use axum::response::Response;
use axum::routing::get;
use axum::Router;
use render::encode::jpeg;
use render::{Cut, Settings};
use serde::Deserialize;
use serde_json::{json, Value};
use tokio::sync::mpsc;
use tokio::task::JoinHandle;

use super::scene::SceneRequest;
use crate::activity::Client;
use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::eval::imaging::{self, CameraRequest, SIDES};
use crate::eval::model::Prepared;
use crate::eval::EvalError;
use crate::extract::Upgrade;
use crate::sockets::{SocketPlace, WatchedSocket};

/// JPEG qualities of draft and full frames.
const DRAFT_JPEG: u8 = 70;
const FULL_JPEG: u8 = render::encode::JPEG_QUALITY;

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/live", get(live))
}

async fn live(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Upgrade(ws): Upgrade,
    place: SocketPlace,
) -> Response {
    let limit = state.body_bytes;
    ws.max_message_size(limit).on_upgrade(move |socket| LiveView::new(state, caller, client).run(place.watch(socket)))
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
enum Incoming {
    Scene(SceneRequest),
    Camera(CameraMessage),
}

#[derive(Clone, Copy, Deserialize)]
struct CameraMessage {
    #[serde(flatten)]
    camera: CameraRequest,
    width: usize,
    height: usize,
    #[serde(default)]
    quality: Quality,
    /// The client's number for the request, echoed in its frame.
    #[serde(default)]
    seq: Option<u64>,
}

#[derive(Clone, Copy, Default, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
enum Quality {
    Draft,
    #[default]
    Full,
}

/// A finished render: the scene generation it drew, its frame message and JPEG.
type Done = (u64, Result<(Value, Vec<u8>), ApiError>);

struct LiveView {
    state: SharedState,
    /// Who opened the socket, from where: the scenes are resolved for them.
    caller: Caller,
    client: Client,
    scene: Option<(Arc<Prepared>, Option<Cut>)>,
    /// Bumped by each scene, so a render of an older one is not sent.
    generation: u64,
    rendering: Option<JoinHandle<()>>,
    pending: Option<(u64, CameraMessage)>,
    last: Option<(u64, CameraMessage)>,
    cameras: u64,
    done: (mpsc::Sender<Done>, mpsc::Receiver<Done>),
}

fn error_message(e: &ApiError) -> Value {
    let mut message = json!({ "type": "error", "status": e.status.as_u16(), "error": e.message });
    if let Some(diagnostics) = &e.diagnostics {
        message["diagnostics"] = diagnostics.clone();
    }
    message
}

impl LiveView {
    fn new(state: SharedState, caller: Caller, client: Client) -> LiveView {
        LiveView {
            state,
            caller,
            client,
            scene: None,
            generation: 0,
            rendering: None,
            pending: None,
            last: None,
            cameras: 0,
            done: mpsc::channel(4),
        }
    }

    async fn run(mut self, mut socket: WatchedSocket) {
        loop {
            let outgoing = tokio::select! {
                message = socket.recv() => match message {
                    Some(Ok(Message::Text(text))) => self.receive(text.as_str()).await,
                    Some(Ok(Message::Binary(_))) => vec![error_message(&ApiError::bad_request("send JSON text messages"))],
                    Some(Ok(Message::Close(_))) | Some(Err(_)) | None => break,
                    Some(Ok(_)) => Vec::new(),
                },
                Some((generation, result)) = self.done.1.recv() => {
                    self.rendering = None;
                    let mut out = Vec::new();
                    if generation == self.generation {
                        match result {
                            Ok((frame, jpeg)) => {
                                if send(&mut socket, Message::Text(frame.to_string().into())).await.is_err()
                                    || send(&mut socket, Message::Binary(jpeg.into())).await.is_err()
                                {
                                    break;
                                }
                            }
                            Err(e) => out.push(error_message(&e)),
                        }
                    }
                    if let Some(next) = self.pending.take() {
                        self.start(next);
                    }
                    out
                }
            };
            for message in outgoing {
                if send(&mut socket, Message::Text(message.to_string().into())).await.is_err() {
                    break;
                }
            }
        }
        // Dropping the render's future raises its cancel flag, which stops it.
        if let Some(task) = self.rendering.take() {
            task.abort();
        }
    }

    /// Handles one text message; the messages to answer with.
    async fn receive(&mut self, text: &str) -> Vec<Value> {
        let incoming = match serde_json::from_str::<Incoming>(text) {
            Ok(incoming) => incoming,
            Err(e) => {
                return vec![error_message(&ApiError::bad_request(format!("not a scene or camera message: {e}")))]
            }
        };
        match incoming {
            Incoming::Scene(request) => match self.compile(request).await {
                Ok(scene) => {
                    self.scene = Some(scene);
                    self.generation += 1;
                    if self.pending.is_none() {
                        self.pending = self.last.map(|(seq, c)| (seq, CameraMessage { quality: Quality::Full, ..c }));
                    }
                    if self.rendering.is_none() {
                        if let Some(next) = self.pending.take() {
                            self.start(next);
                        }
                    }
                    Vec::new()
                }
                Err(e) => vec![error_message(&e)],
            },
            Incoming::Camera(camera) => {
                self.cameras += 1;
                let seq = camera.seq.unwrap_or(self.cameras);
                if let Err(e) = imaging::check_size(camera.width, camera.height, &SIDES)
                    .and_then(|_| imaging::camera(Some(camera.camera), None))
                {
                    return vec![error_message(&ApiError::from(e))];
                }
                if self.scene.is_none() {
                    return vec![error_message(&ApiError::invalid("send a scene before cameras"))];
                }
                self.last = Some((seq, camera));
                if self.rendering.is_some() {
                    self.pending = Some((seq, camera));
                } else {
                    self.start((seq, camera));
                }
                Vec::new()
            }
        }
    }

    async fn compile(&self, request: SceneRequest) -> Result<(Arc<Prepared>, Option<Cut>), ApiError> {
        let scene = request.resolve(&self.state, &self.caller).await?;
        let prepared = scene.chosen.shown(self.state.eval.prepare(scene.chosen.model.clone()).await)?;
        scene.chosen.record_view(&self.state, &self.caller, &self.client).await;
        Ok((prepared, scene.cut))
    }

    /// Starts rendering `camera` for the current scene.
    fn start(&mut self, (seq, camera): (u64, CameraMessage)) {
        let Some((prepared, cut)) = self.scene.clone() else { return };
        let c = camera.camera;
        let mut settings = Settings::new(
            camera.width,
            camera.height,
            render::Camera { eye: c.eye, target: c.target, up: c.up, fov: c.fov },
        );
        settings.cut = cut;
        let (steps, quality) = match camera.quality {
            Quality::Draft => (render::DRAFT_STEPS, DRAFT_JPEG),
            Quality::Full => (render::FULL_STEPS, FULL_JPEG),
        };
        settings.steps = steps;
        let (state, done, generation) = (self.state.clone(), self.done.0.clone(), self.generation);
        self.rendering = Some(tokio::spawn(async move {
            let result = state
                .eval
                .draw(prepared, settings, move |frame, started| {
                    let bytes = jpeg(&frame, quality).map_err(EvalError::internal)?;
                    let ms = started.elapsed().as_secs_f64() * 1000.0;
                    let message =
                        json!({ "type": "frame", "seq": seq, "width": frame.width, "height": frame.height, "ms": ms });
                    Ok((message, bytes))
                })
                .await
                .map_err(ApiError::from);
            let _ = done.send((generation, result)).await;
        }));
    }
}

async fn send(socket: &mut WatchedSocket, message: Message) -> Result<(), axum::Error> {
    socket.send(message).await
}
