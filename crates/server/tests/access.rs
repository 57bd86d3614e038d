//! Who may do what with a model, against a real server: in local mode (the local user owns
//! everything) the access settings, their validation and restore; with accounts, every model
//! route for every caller (anonymous, another user, an administrator, a viewer, an editor, the
//! owner, a cookie without its CSRF token, a wrong bearer token), asserting the statuses and
//! that nothing a viewer or a stranger receives holds a line of a protected source.

mod common;

use common::{start, BALL};
use serde_json::{json, Value};

/// Local mode: the one local user, who owns every model.
mod local {
    use super::*;

    #[test]
    fn the_local_user_owns_every_model_and_reads_all_of_it() {
        let server = start();
        let id = server.post("/api/models", &json!({ "name": "ball", "source": BALL })).json()["id"].as_i64().unwrap();
        let list = server.get("/api/models").json();
        let model = &list["models"][0];
        assert_eq!(
            (&model["id"], &model["role"], &model["owner"], &model["visibility"], &model["protection"]),
            (&json!(id), &json!("owner"), &Value::Null, &json!("private"), &json!("shapes"))
        );
        let read = server.get(&format!("/api/models/{id}")).json();
        assert_eq!(
            (&read["role"], &read["protection"], &read["source"]),
            (&json!("owner"), &json!("shapes"), &json!(BALL))
        );
        let versions = server.get(&format!("/api/models/{id}/versions")).json();
        assert_eq!(versions["versions"][0]["bytes"], BALL.len());
        let first = server.get(&format!("/api/models/{id}/versions/1")).json();
        assert_eq!((&first["role"], &first["source"]), (&json!("owner"), &json!(BALL)));
    }

    #[test]
    fn access_settings_are_read_and_replaced_whole() {
        let server = start();
        let id = server.post("/api/models", &json!({ "name": "m", "source": BALL })).json()["id"].as_i64().unwrap();
        let path = format!("/api/models/{id}/access");
        let initial = json!({ "visibility": "private", "protection": "shapes", "exports": [], "grants": [] });
        assert_eq!(server.get(&path).json(), initial);

        let asked =
            json!({ "visibility": "public", "protection": "partial", "exports": ["stl", "obj", "obj"], "grants": [] });
        let replaced = server.put(&path, &asked);
        assert_eq!(replaced.status, 200);
        let stored =
            json!({ "visibility": "public", "protection": "partial", "exports": ["obj", "stl"], "grants": [] });
        assert_eq!(replaced.json(), stored);
        assert_eq!(server.get(&path).json(), stored);

        let listed = &server.get("/api/models").json()["models"][0];
        assert_eq!((&listed["visibility"], &listed["protection"]), (&json!("public"), &json!("partial")));
        let read = server.get(&format!("/api/models/{id}")).json();
        assert_eq!((&read["protection"], &read["source"]), (&json!("partial"), &json!(BALL)), "the owner reads any");
    }

    #[test]
    fn bad_access_settings_are_422_and_change_nothing() {
        let server = start();
        let id = server.post("/api/models", &json!({ "name": "m", "source": "" })).json()["id"].as_i64().unwrap();
        let path = format!("/api/models/{id}/access");
        let good = json!({ "visibility": "unlisted", "protection": "source", "exports": ["glb"], "grants": [] });
        server.put(&path, &good);
        let with = |key: &str, value: Value| {
            let mut body = good.clone();
            body[key] = value;
            body
        };
        let cases = [
            (
                with("exports", json!(["obj", "step"])),
                "unknown export format `step`: the formats are obj x3d stl stl-ascii ply glb",
            ),
            (with("grants", json!([{ "user": "nobody", "role": "viewer" }])), "no user named `nobody`"),
            (with("grants", json!([{ "user": "a", "role": "owner" }])), "unknown variant `owner`"),
            (
                with("grants", json!([{ "user": "a", "role": "viewer" }, { "user": "a", "role": "editor" }])),
                "`a` is granted a role more than once",
            ),
            (with("visibility", json!("secret")), "unknown variant `secret`"),
            (with("protection", json!("none")), "unknown variant `none`"),
            (json!({ "visibility": "public", "protection": "source", "exports": [] }), "missing field `grants`"),
        ];
        for (body, message) in cases {
            let reply = server.put(&path, &body);
            assert_eq!(reply.status, 422, "{body}");
            assert!(reply.error().contains(message), "{body}: {}", reply.error());
        }
        let refused = server.put(&path, &with("exports", json!(["step"])));
        assert_eq!(refused.json()["detail"]["formats"], json!(["obj", "x3d", "stl", "stl-ascii", "ply", "glb"]));
        assert_eq!(server.get(&path).json(), good);
        assert_eq!(server.get("/api/models/999/access").status, 404);
        assert_eq!(server.put("/api/models/999/access", &good).status, 404);
    }

    #[test]
    fn restore_saves_an_old_version_as_the_newest() {
        let server = start();
        let id = server.post("/api/models", &json!({ "name": "ball", "source": BALL })).json()["id"].as_i64().unwrap();
        server.put(&format!("/api/models/{id}"), &json!({ "source": "two", "name": "renamed" }));
        let restored = server.post(&format!("/api/models/{id}/restore"), &json!({ "version": 1 }));
        assert_eq!(restored.status, 200);
        assert_eq!(restored.json(), json!({ "id": id, "version": 3, "restored": 1 }));
        let latest = server.get(&format!("/api/models/{id}")).json();
        assert_eq!(
            (&latest["version"], &latest["source"], &latest["name"]),
            (&json!(3), &json!(BALL), &json!("renamed")),
            "the source comes back; the name stays"
        );
        let missing = server.post(&format!("/api/models/{id}/restore"), &json!({ "version": 9 }));
        assert_eq!(missing.status, 404);
        assert!(missing.error().contains("no version 9"));
        assert_eq!(server.post("/api/models/999/restore", &json!({ "version": 1 })).status, 404);
        assert_eq!(server.post(&format!("/api/models/{id}/restore"), &json!({ "version": "x" })).status, 422);
        assert_eq!(server.get(&format!("/api/models/{id}/versions")).json()["versions"].as_array().unwrap().len(), 3);
    }
}

/// A server with accounts: users made in its data folder before it starts, signed in through
/// `POST /api/auth/login`, each request sent with the caller's cookie and CSRF token.
///
/// These need the accounts work (sessions and the `Caller` they give); until it is merged the
/// extractor says every caller is the local user, who owns everything.
mod accounts {
    use std::net::TcpListener;
    use std::path::Path;
    use std::time::Duration;

    use server::{AppState, ServerSettings};

    use super::*;

    /// A planted marker, in a comment and as an unusual constant: no byte sent to a caller who
    /// may not read the source holds either.
    const MARKER: &str = "SECRET-MARKER-5c1e";
    const CONSTANT: &str = "0.7071067811865476";
    const PASSWORD: &str = "a long enough password";

    fn secret_source() -> String {
        format!("-- {MARKER}\nm(x[3], a[1])\n{{\n  m = {CONSTANT} - x[1]*x[1] - x[2]*x[2] - x[3]*x[3];\n}}\n")
    }

    /// A caller: its cookie and CSRF token, or a bearer token, or nothing (anonymous).
    #[derive(Clone, Default)]
    struct Who {
        cookie: Option<String>,
        csrf: Option<String>,
        bearer: Option<String>,
    }

    struct Reply {
        status: u16,
        body: Vec<u8>,
        cookies: Vec<String>,
    }

    impl Reply {
        fn json(&self) -> Value {
            serde_json::from_slice(&self.body).unwrap_or_else(|e| {
                panic!("status {}: not JSON ({e}): {}", self.status, String::from_utf8_lossy(&self.body))
            })
        }

        fn holds(&self, needle: &str) -> bool {
            self.body.windows(needle.len()).any(|w| w == needle.as_bytes())
        }
    }

    struct World {
        base: String,
        agent: ureq::Agent,
        _data: tempfile::TempDir,
    }

    /// Adds an account to the data folder `dir` through the accounts API the CLI uses.
    fn add_user(dir: &Path, name: &str, admin: bool) {
        server::accounts::Accounts::open(dir).unwrap().add(name, PASSWORD, admin).unwrap();
    }

    /// A server whose data folder has the users `ann`, `bob`, `cy`, `dan` and the
    /// administrator `root`, all made before it starts.
    fn world() -> World {
        let data = tempfile::tempdir().unwrap();
        let dir = data.path().join("wrmr");
        let settings = ServerSettings::new(dir.clone());
        drop(AppState::open(&settings).unwrap()); // makes and migrates the database
        for (name, admin) in [("ann", false), ("bob", false), ("cy", false), ("dan", false), ("root", true)] {
            add_user(&dir, name, admin);
        }
        let state = AppState::open(&settings).unwrap();
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let base = format!("http://{}", listener.local_addr().unwrap());
        std::thread::spawn(move || server::serve(listener, state).unwrap());
        let agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(Duration::from_secs(60)))
            .build()
            .into();
        World { base, agent, _data: data }
    }

    impl World {
        fn send(&self, who: &Who, method: &str, path: &str, body: Option<&Value>) -> Reply {
            let mut request = ureq::http::Request::builder().method(method).uri(format!("{}{path}", self.base));
            if let Some(cookie) = &who.cookie {
                request = request.header("cookie", cookie);
            }
            if let Some(csrf) = &who.csrf {
                request = request.header("x-csrf-token", csrf);
            }
            if let Some(token) = &who.bearer {
                request = request.header("authorization", format!("Bearer {token}"));
            }
            let result = match body {
                Some(body) => self.agent.run(
                    request.header("content-type", "application/json").body(body.to_string().into_bytes()).unwrap(),
                ),
                None => self.agent.run(request.body(()).unwrap()),
            };
            let mut response = result.expect("the server answers");
            let cookies = response
                .headers()
                .get_all("set-cookie")
                .iter()
                .map(|v| v.to_str().unwrap().split(';').next().unwrap().to_string())
                .collect();
            let body = response.body_mut().read_to_vec().unwrap();
            Reply { status: response.status().as_u16(), body, cookies }
        }

        fn login(&self, name: &str) -> Who {
            let reply = self.send(
                &Who::default(),
                "POST",
                "/api/auth/login",
                Some(&json!({ "username": name, "password": PASSWORD })),
            );
            assert_eq!(reply.status, 200, "{name} signs in: {}", String::from_utf8_lossy(&reply.body));
            let cookie =
                reply.cookies.iter().find(|c| c.starts_with("wrmr_session=")).expect("a session cookie").clone();
            let csrf = reply.json()["csrf"].as_str().expect("a CSRF token").to_string();
            Who { cookie: Some(cookie), csrf: Some(csrf), bearer: None }
        }

        /// A model `ann` owns with the secret source, shared with `bob` as editor and `cy` as
        /// viewer under `protection` and `visibility`.
        fn shared_model(&self, ann: &Who, visibility: &str, protection: &str) -> i64 {
            let created =
                self.send(ann, "POST", "/api/models", Some(&json!({ "name": "secret", "source": secret_source() })));
            assert_eq!(created.status, 201);
            let id = created.json()["id"].as_i64().unwrap();
            let settings = json!({
                "visibility": visibility, "protection": protection, "exports": ["stl"],
                "grants": [{ "user": "bob", "role": "editor" }, { "user": "cy", "role": "viewer" }],
            });
            let shared = self.send(ann, "PUT", &format!("/api/models/{id}/access"), Some(&settings));
            assert_eq!(shared.status, 200, "{}", String::from_utf8_lossy(&shared.body));
            id
        }

        fn listed(&self, who: &Who, id: i64) -> Option<Value> {
            let list = self.send(who, "GET", "/api/models", None).json();
            list["models"].as_array().unwrap().iter().find(|m| m["id"] == id).cloned()
        }
    }

    /// Every model route for every caller of a private `shapes` model: strangers (anonymous,
    /// another user, an administrator) get 404 everywhere, the viewer reads metadata only and
    /// is refused every change with 403, the editor reads and saves but neither shares nor
    /// deletes, the owner does everything.
    #[test]
    fn every_model_route_for_every_caller() {
        let world = world();
        let ann = world.login("ann");
        let id = world.shared_model(&ann, "private", "shapes");
        let callers = [
            ("anonymous", Who::default()),
            ("dan", world.login("dan")),
            ("root", world.login("root")),
            ("cy", world.login("cy")),
            ("bob", world.login("bob")),
            ("ann", ann.clone()),
        ];
        let source = json!({ "source": secret_source() });
        let settings = world.send(&ann, "GET", &format!("/api/models/{id}/access"), None).json();
        let routes: [(&str, String, Option<&Value>, [u16; 6]); 8] = [
            ("GET", format!("/api/models/{id}"), None, [404, 404, 404, 200, 200, 200]),
            ("GET", format!("/api/models/{id}/versions"), None, [404, 404, 404, 200, 200, 200]),
            ("GET", format!("/api/models/{id}/versions/1"), None, [404, 404, 404, 200, 200, 200]),
            ("PUT", format!("/api/models/{id}"), Some(&source), [404, 404, 404, 403, 200, 200]),
            (
                "POST",
                format!("/api/models/{id}/restore"),
                Some(&json!({ "version": 1 })),
                [404, 404, 404, 403, 200, 200],
            ),
            ("GET", format!("/api/models/{id}/access"), None, [404, 404, 404, 403, 403, 200]),
            ("PUT", format!("/api/models/{id}/access"), Some(&settings), [404, 404, 404, 403, 403, 200]),
            ("DELETE", format!("/api/models/{id}"), None, [404, 404, 404, 403, 403, 204]),
        ];
        for (method, path, body, statuses) in &routes {
            for ((name, who), &status) in callers.iter().zip(statuses) {
                let reply = world.send(who, method, path, *body);
                let case = format!("{name} {method} {path}");
                assert_eq!(reply.status, status, "{case}: {}", String::from_utf8_lossy(&reply.body));
                if status != 204 {
                    reply.json();
                }
                if !matches!(*name, "bob" | "ann") {
                    assert!(!reply.holds(MARKER) && !reply.holds(CONSTANT), "{case} holds the source");
                }
                if reply.status == 404 {
                    assert_eq!(
                        reply.json()["error"],
                        format!("there is no model {id}"),
                        "{case}: existence not revealed"
                    );
                }
            }
        }
        let new_model = json!({ "name": "mine", "source": secret_source() });
        let created = world.send(&Who::default(), "POST", "/api/models", Some(&new_model));
        assert_eq!((created.status, created.json()["error"].as_str()), (401, Some("sign in to save models")));
        for (name, who) in &callers[1..] {
            let created = world.send(who, "POST", "/api/models", Some(&new_model));
            assert_eq!(created.status, 201, "{name} creates a model");
            let id = created.json()["id"].as_i64().unwrap();
            let listed = world.listed(who, id).expect("its owner lists it");
            assert_eq!((&listed["role"], &listed["owner"]), (&json!("owner"), &json!(name)));
        }
    }

    /// What each caller reads of a private `shapes` model and sees of it in the list.
    #[test]
    fn each_role_reads_what_it_may() {
        let world = world();
        let ann = world.login("ann");
        let (bob, cy, dan) = (world.login("bob"), world.login("cy"), world.login("dan"));
        let id = world.shared_model(&ann, "private", "shapes");

        let viewer = world.send(&cy, "GET", &format!("/api/models/{id}"), None).json();
        assert_eq!(
            (&viewer["role"], &viewer["protection"], &viewer["name"]),
            (&json!("viewer"), &json!("shapes"), &json!("secret"))
        );
        assert!(viewer.get("source").is_none());
        let versions = world.send(&cy, "GET", &format!("/api/models/{id}/versions"), None).json();
        assert!(versions["versions"][0].get("bytes").is_none(), "a source's size is something about it");
        assert_eq!(versions["versions"][0]["version"], 1);
        let editor = world.send(&bob, "GET", &format!("/api/models/{id}"), None).json();
        assert_eq!((&editor["role"], &editor["source"]), (&json!("editor"), &json!(secret_source())));

        for (who, role) in [(&ann, "owner"), (&bob, "editor"), (&cy, "viewer")] {
            let listed = world.listed(who, id).unwrap_or_else(|| panic!("{role} lists it"));
            assert_eq!(
                (&listed["role"], &listed["owner"], &listed["visibility"]),
                (&json!(role), &json!("ann"), &json!("private"))
            );
        }
        assert!(world.listed(&dan, id).is_none() && world.listed(&Who::default(), id).is_none());

        let saved = world.send(&bob, "PUT", &format!("/api/models/{id}"), Some(&json!({ "source": "by bob" })));
        assert_eq!(saved.status, 200);
        let refused = world.send(&cy, "PUT", &format!("/api/models/{id}"), Some(&json!({ "source": "by cy" })));
        assert_eq!(refused.status, 403);
        assert!(refused.json()["error"].as_str().unwrap().contains("viewer"));
        assert_eq!(world.send(&ann, "GET", &format!("/api/models/{id}"), None).json()["source"], "by bob");
    }

    /// An open (`source`) model gives its viewers the source; `public` lists it for everyone
    /// and `unlisted` lets anyone with its id view it without listing it.
    #[test]
    fn open_public_and_unlisted_models() {
        let world = world();
        let ann = world.login("ann");
        let dan = world.login("dan");
        let anonymous = Who::default();
        let public = world.shared_model(&ann, "public", "source");
        for who in [&dan, &anonymous] {
            let read = world.send(who, "GET", &format!("/api/models/{public}"), None).json();
            assert_eq!((&read["role"], &read["source"]), (&json!("viewer"), &json!(secret_source())));
            let listed = world.listed(who, public).expect("a public model is listed");
            assert_eq!(
                (&listed["role"], &listed["owner"], &listed["visibility"]),
                (&json!("viewer"), &json!("ann"), &json!("public"))
            );
            let save = world.send(who, "PUT", &format!("/api/models/{public}"), Some(&json!({ "source": "x" })));
            assert_eq!(save.status, 403);
        }

        let unlisted = world.shared_model(&ann, "unlisted", "pictures");
        for who in [&dan, &anonymous] {
            let read = world.send(who, "GET", &format!("/api/models/{unlisted}"), None);
            assert_eq!(read.status, 200);
            assert_eq!((&read.json()["role"], &read.json()["protection"]), (&json!("viewer"), &json!("pictures")));
            assert!(!read.holds(MARKER) && !read.holds(CONSTANT));
            assert!(world.listed(who, unlisted).is_none(), "an unlisted model is not listed");
        }
    }

    /// Grants name existing users other than the owner; a cookie without its CSRF token
    /// changes nothing; a wrong bearer token is refused.
    #[test]
    fn grants_csrf_and_tokens() {
        let world = world();
        let ann = world.login("ann");
        let id = world.shared_model(&ann, "private", "shapes");
        let path = format!("/api/models/{id}/access");
        let before = world.send(&ann, "GET", &path, None).json();
        let grant = |user: &str| json!({ "visibility": "public", "protection": "source", "exports": [], "grants": [{ "user": user, "role": "viewer" }] });
        let to_owner = world.send(&ann, "PUT", &path, Some(&grant("ann")));
        assert_eq!(to_owner.status, 422);
        assert!(to_owner.json()["error"].as_str().unwrap().contains("`ann` owns model"));
        let unknown = world.send(&ann, "PUT", &path, Some(&grant("zed")));
        assert_eq!(unknown.status, 422);
        assert!(unknown.json()["error"].as_str().unwrap().contains("`zed`"));
        assert_eq!(world.send(&ann, "GET", &path, None).json(), before);
        assert_eq!(before["grants"], json!([{ "user": "bob", "role": "editor" }, { "user": "cy", "role": "viewer" }]));

        let no_csrf = Who { csrf: None, ..ann.clone() };
        let forged = world.send(&no_csrf, "PUT", &format!("/api/models/{id}"), Some(&json!({ "source": "forged" })));
        assert_eq!(forged.status, 403);
        assert_eq!(world.send(&ann, "GET", &format!("/api/models/{id}"), None).json()["source"], secret_source());
        let wrong = Who { bearer: Some("not-a-token".into()), ..Who::default() };
        assert_eq!(world.send(&wrong, "GET", &format!("/api/models/{id}"), None).status, 401);
    }
}
