//! `/api/slides`: a matrix of views around a model (`render::slides`), announced by `POST`
//! (which compiles the model once) and fetched image by image by `GET`, each JPEG rendered on
//! first request and kept in the server's [`crate::slides::cache`], unless it was rendered
//! ahead ([`crate::slides::ahead`]); `GET /api/slides/{key}` tells how much is kept.

use axum::extract::State;
use axum::http::header::{CACHE_CONTROL, CONTENT_TYPE};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use render::slides::Grid;
use serde::Deserialize;
use serde_json::{json, Value};

use super::scene::SceneRequest;
use crate::activity::Client;
use crate::app::SharedState;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::eval::imaging::{self, SLIDE_SIDES};
use crate::extract::{Json, Path};
use crate::model_choice::Chosen;

pub(crate) fn router() -> Router<SharedState> {
    Router::new()
        .route("/api/slides", post(announce))
        .route("/api/slides/{key}", get(progress))
        .route("/api/slides/{key}/{i}/{j}", get(slide))
}

/// A deck of slides as `POST /api/slides` and the session's `slides` message name it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub(crate) struct DeckRequest {
    #[serde(flatten)]
    scene: SceneRequest,
    grid: [usize; 2],
    size: [usize; 2],
}

/// A deck announced: its key, grid, the answer that names it to the client, and the model.
pub(crate) struct Announced {
    pub(crate) key: String,
    pub(crate) grid: Grid,
    pub(crate) answer: Value,
    pub(crate) chosen: Chosen,
}

/// Checks the request, and compiles the model `caller` names into a deck in the cache unless
/// it is there.
pub(crate) async fn announce_deck(
    state: &SharedState,
    caller: &Caller,
    req: &DeckRequest,
) -> Result<Announced, ApiError> {
    let grid = Grid::new(req.grid[0], req.grid[1]).map_err(ApiError::invalid)?;
    let [width, height] = req.size;
    imaging::check_size(width, height, &SLIDE_SIDES)?;
    let scene = req.scene.resolve(state, caller).await?;
    let key = scene.chosen.shown(state.slides.announce(scene.chosen.model.clone(), scene.cut, grid, req.size).await)?;
    let answer = json!({
        "key": key,
        "grid": [grid.lon, grid.lat],
        "size": [width, height],
        "url": format!("/api/slides/{key}/{{lon}}/{{lat}}"),
        "longitudes": (0..grid.lon).map(|i| grid.longitude(i)).collect::<Vec<_>>(),
        "latitudes": (0..grid.lat).map(|j| grid.latitude(j)).collect::<Vec<_>>(),
    });
    Ok(Announced { key, grid, answer, chosen: scene.chosen })
}

async fn announce(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Json(req): Json<DeckRequest>,
) -> Result<axum::Json<Value>, ApiError> {
    let announced = announce_deck(&state, &caller, &req).await?;
    announced.chosen.record_view(&state, &caller, &client).await;
    Ok(axum::Json(announced.answer))
}

fn unknown(key: &str) -> ApiError {
    ApiError::not_found(format!(
        "there are no slides `{key}` (the server may have let them go): POST /api/slides again"
    ))
}

/// How much of a deck is rendered: the views kept and whether more are being rendered ahead.
async fn progress(State(state): State<SharedState>, Path(key): Path<String>) -> Result<axum::Json<Value>, ApiError> {
    let deck = state.slides.cache.deck(&key).ok_or_else(|| unknown(&key))?;
    Ok(axum::Json(json!({
        "key": key,
        "grid": [deck.grid.lon, deck.grid.lat],
        "size": [deck.width, deck.height],
        "views": deck.grid.len(),
        "kept": state.slides.cache.kept(&key),
        "rendering_ahead": state.slides.ahead.rendering(&key),
    })))
}

async fn slide(
    State(state): State<SharedState>,
    Path((key, i, j)): Path<(String, usize, usize)>,
) -> Result<Response, ApiError> {
    let deck = state.slides.cache.deck(&key).ok_or_else(|| unknown(&key))?;
    if i >= deck.grid.lon || j >= deck.grid.lat {
        return Err(ApiError::not_found(format!(
            "the slides `{key}` have views 0..{} by 0..{}, not ({i}, {j})",
            deck.grid.lon, deck.grid.lat
        )));
    }
    let bytes = state.slides.image(&key, deck, i, j).await?;
    let headers = [(CONTENT_TYPE, "image/jpeg"), (CACHE_CONTROL, "private, max-age=3600")];
    Ok((headers, bytes.as_ref().clone()).into_response())
}
