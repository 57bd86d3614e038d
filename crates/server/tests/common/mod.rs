//! A real server on a free port with a temporary data folder, and a plain HTTP client for it.

#![allow(dead_code)] // each test binary uses its own part of these helpers

use std::net::TcpListener;
use std::path::PathBuf;
use std::time::Duration;

use serde_json::Value;
use server::{AppState, ServerLimits, ServerSettings};

pub struct Server {
    pub base: String,
    agent: ureq::Agent,
    _data: tempfile::TempDir,
}

pub struct Reply {
    pub status: u16,
    pub content_type: String,
    pub disposition: String,
    pub headers: ureq::http::HeaderMap,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!("status {}: not JSON ({e}): {}", self.status, String::from_utf8_lossy(&self.body))
        })
    }

    /// A response header, if present.
    pub fn header(&self, name: &str) -> Option<String> {
        self.headers.get(name).map(|v| v.to_str().unwrap().to_string())
    }

    /// The `error` message of a JSON error body, checking its shape.
    pub fn error(&self) -> String {
        let body = self.json();
        body["error"].as_str().unwrap_or_else(|| panic!("no error message in {body}")).to_string()
    }
}

pub fn start() -> Server {
    start_with(ServerLimits::default())
}

pub fn start_with(limits: ServerLimits) -> Server {
    let data = tempfile::tempdir().unwrap();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let state = AppState::open(&ServerSettings { limits, ..ServerSettings::new(data.path().join("wrmr")) }).unwrap();
    std::thread::spawn(move || server::serve(listener, state).unwrap());
    let agent = ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(120)))
        .build()
        .into();
    Server { base, agent, _data: data }
}

impl Server {
    /// The server's data folder (its database), for `server::accounts`.
    pub fn data_dir(&self) -> PathBuf {
        self._data.path().join("wrmr")
    }

    /// Any request, with extra headers (cookies, tokens, origins) and an optional JSON body.
    pub fn send(&self, method: &str, path: &str, headers: &[(&str, &str)], body: Option<&Value>) -> Reply {
        let mut request = ureq::http::Request::builder().method(method).uri(format!("{}{path}", self.base));
        for (name, value) in headers {
            request = request.header(*name, *value);
        }
        match body {
            Some(body) => {
                let request = request.header("content-type", "application/json").body(body.to_string()).unwrap();
                reply(self.agent.run(request))
            }
            None => reply(self.agent.run(request.body(()).unwrap())),
        }
    }

    pub fn get(&self, path: &str) -> Reply {
        reply(self.agent.get(format!("{}{path}", self.base)).call())
    }

    pub fn delete(&self, path: &str) -> Reply {
        reply(self.agent.delete(format!("{}{path}", self.base)).call())
    }

    pub fn post(&self, path: &str, body: &Value) -> Reply {
        self.post_raw(path, body.to_string().as_bytes())
    }

    pub fn post_raw(&self, path: &str, body: &[u8]) -> Reply {
        let request = self.agent.post(format!("{}{path}", self.base)).header("content-type", "application/json");
        reply(request.send(body))
    }

    pub fn put(&self, path: &str, body: &Value) -> Reply {
        let request = self.agent.put(format!("{}{path}", self.base)).header("content-type", "application/json");
        reply(request.send(body.to_string().as_bytes()))
    }
}

fn reply(result: Result<ureq::http::Response<ureq::Body>, ureq::Error>) -> Reply {
    let mut response = result.expect("the server answers");
    let header = |name: &str| response.headers().get(name).map(|v| v.to_str().unwrap().to_string()).unwrap_or_default();
    let (content_type, disposition) = (header("content-type"), header("content-disposition"));
    let body = response.body_mut().with_config().limit(1 << 30).read_to_vec().unwrap();
    let headers = response.headers().clone();
    Reply { status: response.status().as_u16(), content_type, disposition, headers, body }
}

/// A coloured ball of radius `a[1]` (default 3) at the origin.
pub const BALL: &str = "-- a ball\n-- @param a[1] radius 1..5 = 3\nball(x[3], a[1], s[3])\n{\n  array c[3];\n  c = [0, 0, 0];\n  s = [1, 0, 0];\n  ball = hfSphere(x, c, a[1]);\n}\n";

/// A model whose every point costs tens of thousands of operations.
pub fn heavy_model() -> String {
    "heavy(x[3], a[1])\n{\n  r = 0;\n  i = 0;\n  while i < 20000 loop\n    r = r + sin(x[1] * i + x[2]);\n    i = i + 1;\n  endloop;\n  heavy = r;\n}\n".to_string()
}

/// A decoded `WRSL` slice: its size, axes and RGBA pixels.
pub struct Slice {
    pub size: usize,
    pub u: [f32; 3],
    pub v: [f32; 3],
    pub pixels: Vec<[u8; 4]>,
}

impl Slice {
    pub fn parse(bytes: &[u8]) -> Slice {
        assert_eq!(&bytes[..4], b"WRSL");
        let word = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        let float = |i: usize| f32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        assert_eq!(word(4), 1);
        let size = word(8) as usize;
        assert_eq!(bytes.len(), 36 + 4 * size * size);
        let pixels = bytes[36..].chunks(4).map(|p| p.try_into().unwrap()).collect();
        Slice { size, u: [float(12), float(16), float(20)], v: [float(24), float(28), float(32)], pixels }
    }

    pub fn pixel(&self, row: usize, col: usize) -> [u8; 4] {
        self.pixels[row * self.size + col]
    }
}

/// A decoded `WRMS` mesh.
pub struct WireMesh {
    pub flags: u32,
    pub bounds: [f32; 6],
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub colours: Vec<[u8; 4]>,
    pub triangles: Vec<[u32; 3]>,
}

impl WireMesh {
    /// Parses the format of docs/API.md, checking its sizes exactly.
    pub fn parse(bytes: &[u8]) -> WireMesh {
        assert_eq!(&bytes[..4], b"WRMS");
        let word = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        let float = |i: usize| f32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        assert_eq!(word(4), 1);
        let (n, t, flags) = (word(8) as usize, word(12) as usize, word(16));
        let bounds = std::array::from_fn(|k| float(20 + 4 * k));
        let mut at = 44;
        let mut vectors = |count: usize| -> Vec<[f32; 3]> {
            let v = (0..count).map(|i| std::array::from_fn(|k| float(at + 12 * i + 4 * k))).collect();
            at += 12 * count;
            v
        };
        let positions = vectors(n);
        let normals = vectors(if flags & 1 != 0 { n } else { 0 });
        let colour_count = if flags & 2 != 0 { n } else { 0 };
        let colours = bytes[at..at + 4 * colour_count].chunks(4).map(|c| c.try_into().unwrap()).collect();
        at += 4 * colour_count;
        let triangles = (0..t).map(|i| std::array::from_fn(|k| word(at + 12 * i + 4 * k))).collect();
        assert_eq!(bytes.len(), at + 12 * t);
        WireMesh { flags, bounds, positions, normals, colours, triangles }
    }
}
