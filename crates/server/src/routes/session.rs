//! `/api/session`: the adaptive engine over a WebSocket (web/js/adaptive.js). The client
//! sends its profile whenever it measures, the model it shows, the user's override and
//! pings; the server answers every ping at once and, whenever it has both a profile and a
//! model, a decision from one `adapt::Decider` per connection, so hysteresis holds across
//! the session, among the modes the caller may have of the model (a viewer of a protected
//! model only those its protection allows). A model's cost is measured on the evaluation pool while pings go on being
//! answered; a newer model cancels the measurement of the older one. When the decision is
//! server-images and the client has said which slides it would show, that deck is announced
//! to it and rendered ahead ([`crate::slides::ahead`]).

use adapt::{Decider, Mode, ModelCost, Profile};
use axum::extract::ws::Message;
use axum::extract::State;
use axum::response::Response;
use axum::routing::get;
use axum::Router;
use serde::Deserialize;
use serde_json::{json, Value};
use tokio::task::JoinHandle;

use super::adapt::{model_cost, profile};
use super::slides::{announce_deck, DeckRequest};
use crate::activity::Client;
use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::eval::imaging::ViewRequest;
use crate::extract::Upgrade;
use crate::model_choice::{Chosen, ModelChoice};
use crate::slides::ahead::{self, nearest, Claim};
use crate::sockets::{SocketPlace, WatchedSocket};

pub(crate) fn router() -> Router<SharedState> {
    Router::new().route("/api/session", get(upgrade))
}

async fn upgrade(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Upgrade(ws): Upgrade,
    place: SocketPlace,
) -> Response {
    let limit = state.body_bytes;
    ws.max_message_size(limit).on_upgrade(move |socket| session(place.watch(socket), state, caller, client))
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
enum ClientMessage {
    Profile {
        profile: Value,
    },
    Model {
        #[serde(flatten)]
        model: ModelChoice,
    },
    Override {
        #[serde(default)]
        mode: Option<String>,
    },
    Ping {
        #[serde(default)]
        t: Value,
    },
    Slides(WantedSlides),
}

/// The slides the client would turn through in server-images mode, and the view it looks from.
#[derive(Clone, Deserialize)]
struct WantedSlides {
    #[serde(flatten)]
    deck: DeckRequest,
    #[serde(default)]
    view: Option<ViewRequest>,
}

#[derive(Default)]
struct AdaptiveSession {
    decider: Decider,
    profile: Option<Profile>,
    cost: Option<ModelCost>,
    mode: Option<Mode>,
    slides: Option<WantedSlides>,
    /// The last deck announced (or tried) in server-images mode, so each is announced once.
    announced: Option<DeckRequest>,
    /// This client's wish for that deck rendered ahead, withdrawn as it leaves the mode.
    claim: Option<Claim>,
}

impl AdaptiveSession {
    /// The decision for what is known, once there is a profile and a model.
    fn decision(&mut self) -> Option<Value> {
        let (profile, cost) = (self.profile.as_ref()?, self.cost.as_ref()?);
        let update = self.decider.update(profile, cost);
        let d = update.decision;
        self.mode = Some(d.mode);
        Some(json!({
            "type": "decision", "mode": d.mode, "reason": d.reason, "estimates": d.estimates,
            "switched": update.switched,
        }))
    }

    /// The slides to announce and render ahead: the client's, once in server-images mode.
    fn slides_due(&mut self) -> Option<WantedSlides> {
        if self.mode != Some(Mode::ServerImages) {
            (self.announced, self.claim) = (None, None);
            return None;
        }
        let slides = self.slides.as_ref()?;
        if self.announced.as_ref() == Some(&slides.deck) {
            return None;
        }
        self.announced = Some(slides.deck.clone());
        Some(slides.clone())
    }

    /// Handles one text message: what to answer with, and a model to measure.
    fn receive(&mut self, text: &str) -> (Option<Value>, Option<ModelChoice>) {
        let message = match serde_json::from_str::<ClientMessage>(text) {
            Ok(message) => message,
            Err(e) => return (Some(error(&format!("the message is not understood: {e}"), 400)), None),
        };
        match message {
            ClientMessage::Ping { t } => (Some(json!({ "type": "pong", "t": t })), None),
            ClientMessage::Profile { profile: value } => match profile(&value) {
                Ok(p) => {
                    self.profile = Some(p);
                    (self.decision(), None)
                }
                Err(e) => (Some(error(&e.message, 400)), None),
            },
            ClientMessage::Model { model } => (None, Some(model)),
            ClientMessage::Slides(slides) => {
                self.slides = Some(slides);
                (None, None)
            }
            ClientMessage::Override { mode } => {
                let pinned = match mode.as_deref().map(|name| Mode::parse(name).ok_or(name)).transpose() {
                    Ok(pinned) => pinned,
                    Err(name) => {
                        let names: Vec<&str> = Mode::ALL.iter().map(|m| m.name()).collect();
                        let message = format!("there is no mode `{name}`; the modes are {}", names.join(", "));
                        return (Some(error(&message, 400)), None);
                    }
                };
                self.decider.set_override(pinned);
                (self.decision(), None)
            }
        }
    }
}

fn error(message: &str, status: u16) -> Value {
    json!({ "type": "error", "error": message, "status": status })
}

fn api_error(e: ApiError) -> Value {
    let mut value = error(&e.message, e.status.as_u16());
    if let Some(diagnostics) = e.diagnostics {
        value["diagnostics"] = diagnostics;
    }
    value
}

/// Announces the deck and has it rendered ahead from the client's view: the `slides` message
/// for the client, and its claim on the rendering.
async fn announce(state: SharedState, caller: Caller, slides: WantedSlides) -> Result<(Value, Claim), ApiError> {
    let announced = announce_deck(&state, &caller, &slides.deck).await?;
    let grid = announced.grid;
    let first = slides.view.map_or((0, grid.lat / 2), |v| nearest(grid, v.azimuth, v.elevation));
    let claim = ahead::claim(&state.slides, &announced.key, first);
    let mut message = announced.answer;
    message["type"] = json!("slides");
    Ok((message, claim))
}

async fn session(mut socket: WatchedSocket, state: SharedState, caller: Caller, client: Client) {
    let mut session = AdaptiveSession::default();
    let mut measuring: Option<JoinHandle<Result<(ModelCost, Chosen), ApiError>>> = None;
    let mut announcing: Option<JoinHandle<Result<(Value, Claim), ApiError>>> = None;
    loop {
        let answer = tokio::select! {
            message = socket.recv() => match message {
                Some(Ok(Message::Text(text))) => {
                    let (answer, model) = session.receive(text.as_str());
                    if let Some(model) = model {
                        if let Some(old) = measuring.take() {
                            old.abort();
                        }
                        let (state, caller) = (state.clone(), caller.clone());
                        measuring = Some(tokio::spawn(async move { model_cost(&state, &caller, &model).await }));
                    }
                    answer
                }
                Some(Ok(Message::Binary(_))) => Some(error("the session takes JSON text messages", 400)),
                Some(Ok(Message::Ping(_) | Message::Pong(_))) => None,
                Some(Ok(Message::Close(_)) | Err(_)) | None => break,
            },
            measured = async { measuring.as_mut().expect("guarded by the branch condition").await }, if measuring.is_some() => {
                measuring = None;
                match measured {
                    Ok(Ok((cost, chosen))) => {
                        session.cost = Some(cost);
                        session.decider.set_allowed(chosen.modes());
                        chosen.record_view(&state, &caller, &client).await;
                        session.decision()
                    }
                    Ok(Err(e)) => Some(api_error(e)),
                    Err(join) => Some(api_error(ApiError::internal(join))),
                }
            }
            announced = async { announcing.as_mut().expect("guarded by the branch condition").await }, if announcing.is_some() => {
                announcing = None;
                match announced {
                    // Slides for a mode the client has left meanwhile are not wanted.
                    Ok(Ok((message, claim))) => (session.mode == Some(Mode::ServerImages)).then(|| {
                        session.claim = Some(claim);
                        message
                    }),
                    Ok(Err(e)) => Some(api_error(e)),
                    Err(join) => Some(api_error(ApiError::internal(join))),
                }
            }
        };
        if let Some(answer) = answer {
            if socket.send(Message::Text(answer.to_string().into())).await.is_err() {
                break;
            }
        }
        if let Some(slides) = session.slides_due() {
            if let Some(old) = announcing.take() {
                old.abort();
            }
            announcing = Some(tokio::spawn(announce(state.clone(), caller.clone(), slides)));
        }
    }
    if let Some(task) = measuring {
        task.abort();
    }
    if let Some(task) = announcing {
        task.abort();
    }
}
