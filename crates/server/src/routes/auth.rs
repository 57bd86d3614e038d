//! `/api/auth`: signing in and out, who is signed in, the first account of a local server, and
//! personal API tokens (docs/API.md "Accounts and sign-in"). No answer holds a password, and
//! a token appears only in the answer that makes it.

use axum::extract::State;
use axum::http::header::SET_COOKIE;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{delete, get, post};
use axum::Router;
use serde::Deserialize;
use serde_json::{json, Value};

use crate::accounts;
use crate::activity::{self, Action, Client};
use crate::app::SharedState;
use crate::auth::{self, session, token, Caller, Identity, Refused, User, Via};
use crate::error::ApiError;
use crate::extract::{Json, Path};
use crate::store::NewUser;

pub(crate) fn router() -> Router<SharedState> {
    Router::new()
        .route("/api/auth/me", get(me))
        .route("/api/auth/login", post(login))
        .route("/api/auth/logout", post(logout))
        .route("/api/auth/setup", post(setup))
        .route("/api/auth/tokens", get(list_tokens).post(create_token))
        .route("/api/auth/tokens/{id}", delete(revoke_token))
}

/// A user name and password. Not `Debug`: nothing may print the password.
#[derive(Deserialize)]
struct Credentials {
    username: String,
    password: String,
}

#[derive(Deserialize)]
struct NewToken {
    #[serde(default)]
    username: Option<String>,
    #[serde(default)]
    password: Option<String>,
    #[serde(default)]
    name: Option<String>,
    /// The token's lifetime in seconds; none: until revoked.
    #[serde(default)]
    expires_in: Option<u64>,
}

fn user_json(user: &User) -> Value {
    json!({ "name": user.name, "admin": user.admin })
}

fn sign_in_first() -> ApiError {
    ApiError::new(StatusCode::UNAUTHORIZED, "sign in first")
}

async fn record(state: &SharedState, caller: &Caller, client: &Client, action: Action) {
    activity::record(state, activity::Event::new(caller, client, action)).await;
}

async fn me(identity: Identity, client: Client) -> axum::Json<Value> {
    axum::Json(match (&identity.caller, &identity.via) {
        (Caller::Local, _) => json!({
            "mode": "local",
            "user": { "name": "local", "admin": true },
            "setup": client.address.is_some_and(auth::is_loopback),
        }),
        (Caller::Anonymous, _) => json!({ "mode": "accounts", "user": null }),
        (Caller::User(user), Via::Session { csrf, .. }) => {
            json!({ "mode": "accounts", "user": user_json(user), "csrf": csrf.expose() })
        }
        (Caller::User(user), _) => json!({ "mode": "accounts", "user": user_json(user) }),
    })
}

/// Starts a session for `user`: the answer with the cookie and the CSRF token.
async fn signed_in(state: &SharedState, client: &Client, user: User, status: StatusCode) -> Result<Response, ApiError> {
    let (cookie, csrf) = session::start(state, &user).await?;
    let body = json!({ "user": user_json(&user), "csrf": csrf.expose() });
    record(state, &Caller::User(user), client, Action::Login).await;
    Ok((status, [(SET_COOKIE, cookie)], axum::Json(body)).into_response())
}

async fn login(
    State(state): State<SharedState>,
    client: Client,
    Json(body): Json<Credentials>,
) -> Result<Response, Refused> {
    let user = auth::check_password(&state, &client, &body.username, body.password).await?;
    Ok(signed_in(&state, &client, user, StatusCode::OK).await?)
}

async fn logout(State(state): State<SharedState>, identity: Identity, client: Client) -> Result<Response, ApiError> {
    if let Via::Session { id_hash, .. } = identity.via {
        session::end(&state, id_hash).await?;
        record(&state, &identity.caller, &client, Action::Logout).await;
    }
    Ok((StatusCode::NO_CONTENT, [(SET_COOKIE, session::removal(state.auth.behind_tls))]).into_response())
}

/// The first account, made from the local machine while the server is in local mode: an
/// admin that claims every model made so far, signed in at once.
async fn setup(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Json(body): Json<Credentials>,
) -> Result<Response, ApiError> {
    if caller != Caller::Local {
        return Err(ApiError::new(
            StatusCode::FORBIDDEN,
            "accounts exist already: the first account is made only in local mode",
        ));
    }
    if !client.address.is_some_and(auth::is_loopback) {
        return Err(ApiError::new(
            StatusCode::FORBIDDEN,
            "the first account is made only from this machine (a loopback address)",
        ));
    }
    let Credentials { username: name, password } = body;
    let prepare_name = name.clone();
    let permit = state.auth.password_checks.acquire().await.map_err(ApiError::internal)?;
    let prepared = tokio::task::spawn_blocking(move || accounts::prepare(&prepare_name, &password))
        .await
        .map_err(ApiError::internal)?;
    drop(permit);
    let phc = prepared.map_err(|e| ApiError::invalid(e.to_string()))?;
    let added = state.store.run(move |store| store.add_user(&name, &phc, true, true)).await?;
    let NewUser::Added { user, .. } = added else {
        return Err(ApiError::new(
            StatusCode::FORBIDDEN,
            "accounts exist already: the first account is made only in local mode",
        ));
    };
    state.auth.mode.accounts_created();
    signed_in(&state, &client, User::from(user), StatusCode::CREATED).await
}

async fn create_token(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Json(body): Json<NewToken>,
) -> Result<Response, Refused> {
    let user = match (body.username, body.password) {
        (Some(username), Some(password)) => auth::check_password(&state, &client, &username, password).await?,
        (None, None) => match caller {
            Caller::User(user) => user,
            Caller::Local => {
                return Err(ApiError::new(
                    StatusCode::FORBIDDEN,
                    "local mode has no accounts; a token belongs to an account",
                )
                .into())
            }
            Caller::Anonymous => return Err(sign_in_first().into()),
        },
        _ => return Err(ApiError::invalid("give both \"username\" and \"password\", or neither and sign in").into()),
    };
    let name = body.name.unwrap_or_else(|| "token".to_string());
    if name.is_empty() || name.chars().count() > token::MAX_NAME_CHARS {
        return Err(ApiError::invalid(format!("a token's name is 1 to {} characters", token::MAX_NAME_CHARS)).into());
    }
    if body.expires_in.is_some_and(|s| s == 0 || s > token::MAX_SECONDS) {
        return Err(ApiError::invalid(format!("\"expires_in\" is 1 to {} seconds", token::MAX_SECONDS)).into());
    }
    let (info, secret) = token::create(&state, &user, name, body.expires_in).await?;
    record(&state, &Caller::User(user), &client, Action::TokenCreated).await;
    let body = json!({
        "id": info.id,
        "name": info.name,
        "token": secret.expose(),
        "created": info.created,
        "expires": info.expires,
    });
    Ok((StatusCode::CREATED, axum::Json(body)).into_response())
}

async fn list_tokens(State(state): State<SharedState>, caller: Caller) -> Result<axum::Json<Value>, ApiError> {
    let tokens = match caller {
        Caller::User(user) => state.store.run(move |store| store.tokens(user.id)).await?,
        Caller::Local => Vec::new(),
        Caller::Anonymous => return Err(sign_in_first()),
    };
    Ok(axum::Json(json!({ "tokens": tokens })))
}

async fn revoke_token(
    State(state): State<SharedState>,
    caller: Caller,
    client: Client,
    Path(id): Path<i64>,
) -> Result<StatusCode, ApiError> {
    let Caller::User(user) = &caller else { return Err(sign_in_first()) };
    let user_id = user.id;
    if !state.store.run(move |store| store.revoke_token(user_id, id)).await? {
        return Err(ApiError::not_found(format!("you have no token {id}")));
    }
    record(&state, &caller, &client, Action::TokenRevoked).await;
    Ok(StatusCode::NO_CONTENT)
}
