//! The evaluation layer: everything the server computes from a model (compile reports,
//! meshes, images, slices, code, delivery costs), with its own error type [`EvalError`] and
//! its own state, [`Evaluation`]: the [`pool`] the work runs on and the [`compiled`] models
//! kept for the requests that follow. Every evaluation runs as one job on the pool, holding a
//! `frep::Cancel` with the time limit that the request's going away also cancels. Routes call
//! the methods of [`Evaluation`] and map the result to HTTP; this layer knows nothing of HTTP.

pub(crate) mod compiled;
pub(crate) mod convert;
pub(crate) mod error;
pub(crate) mod imaging;
pub(crate) mod meshing;
pub(crate) mod model;
pub(crate) mod model_cost;
pub(crate) mod plane;
pub(crate) mod pool;

use std::sync::Arc;
use std::time::Instant;

use adapt::ModelCost;
use codegen::Target;
use frep::Cancel;
use mesh::Mesh;
use render::{Frame, Settings};

use compiled::CompiledModels;
use convert::Form;
pub(crate) use error::EvalError;
use meshing::MeshBox;
use model::{ModelRequest, Prepared};
use plane::Plane;
pub(crate) use pool::job_cancel;
use pool::WorkerPool;

use crate::limits::ServerLimits;

pub(crate) struct Evaluation {
    pool: WorkerPool,
    compiler: Compiler,
    triangles: usize,
}

/// Compiles models through the cache, within the complexity limit; cloned into jobs.
#[derive(Clone)]
struct Compiler {
    compiled: Arc<CompiledModels>,
    operations: usize,
}

impl Compiler {
    fn prepare(&self, req: &ModelRequest, cancel: &Cancel) -> Result<Arc<Prepared>, EvalError> {
        self.compiled.get_or_compile(req.key(), cancel, || req.prepare(self.operations, cancel))
    }
}

impl Evaluation {
    pub(crate) fn new(limits: &ServerLimits) -> Evaluation {
        let compiled = Arc::new(CompiledModels::new(limits.compiled_models, limits.compiled_bytes));
        Evaluation {
            pool: WorkerPool::new(limits),
            compiler: Compiler { compiled, operations: limits.operations },
            triangles: limits.triangles,
        }
    }

    /// What the pool is doing now.
    pub(crate) fn pool_state(&self) -> pool::PoolState {
        self.pool.state()
    }

    /// The compiled models kept and their estimated bytes.
    pub(crate) fn compiled_usage(&self) -> (usize, usize) {
        self.compiler.compiled.usage()
    }

    /// The model compiled for evaluation (kept, or compiled on the pool).
    pub(crate) async fn prepare(&self, req: ModelRequest) -> Result<Arc<Prepared>, EvalError> {
        let compiler = self.compiler.clone();
        self.pool.run(move |cancel| compiler.prepare(&req, cancel)).await
    }

    /// The model's mesh over `over`, turned into bytes by `encode` on the pool too.
    pub(crate) async fn mesh<T: Send + 'static>(
        &self,
        req: ModelRequest,
        over: MeshBox,
        encode: impl FnOnce(Mesh) -> Result<T, EvalError> + Send + 'static,
    ) -> Result<T, EvalError> {
        let (compiler, triangles) = (self.compiler.clone(), self.triangles);
        self.pool
            .run(move |cancel| {
                let prepared = compiler.prepare(&req, cancel)?;
                encode(meshing::polygonise(&prepared, &over, cancel, triangles)?)
            })
            .await
    }

    /// The model's image with `settings`, turned into bytes by `encode` on the pool too.
    pub(crate) async fn render<T: Send + 'static>(
        &self,
        req: ModelRequest,
        settings: Settings,
        encode: impl FnOnce(Frame) -> Result<T, EvalError> + Send + 'static,
    ) -> Result<T, EvalError> {
        let compiler = self.compiler.clone();
        self.pool.run(move |cancel| encode(imaging::draw(&*compiler.prepare(&req, cancel)?, &settings, cancel)?)).await
    }

    /// The image of a model already prepared, encoded by `encode`, which is also told when
    /// the render started (once the job had its worker).
    pub(crate) async fn draw<T: Send + 'static>(
        &self,
        prepared: Arc<Prepared>,
        settings: Settings,
        encode: impl FnOnce(Frame, Instant) -> Result<T, EvalError> + Send + 'static,
    ) -> Result<T, EvalError> {
        self.pool
            .run(move |cancel| {
                let started = Instant::now();
                encode(imaging::draw(&prepared, &settings, cancel)?, started)
            })
            .await
    }

    /// [`Evaluation::draw`] as a background job, which yields to every request's job: `None`
    /// when one came first and stopped it.
    pub(crate) async fn draw_in_background<T: Send + 'static>(
        &self,
        prepared: Arc<Prepared>,
        settings: Settings,
        encode: impl FnOnce(Frame) -> Result<T, EvalError> + Send + 'static,
    ) -> Option<Result<T, EvalError>> {
        self.pool.run_background(move |cancel| encode(imaging::draw(&prepared, &settings, cancel)?)).await
    }

    /// The model's `WRSL` picture on the plane.
    pub(crate) async fn slice(&self, req: ModelRequest, plane: Plane) -> Result<Vec<u8>, EvalError> {
        let compiler = self.compiler.clone();
        self.pool.run(move |cancel| plane::slice(&*compiler.prepare(&req, cancel)?, &plane, cancel)).await
    }

    /// The model as `target`'s code in `form`.
    pub(crate) async fn convert(&self, req: ModelRequest, target: Target, form: Form) -> Result<String, EvalError> {
        let operations = self.compiler.operations;
        self.pool.run(move |cancel| convert::generate(&req, target, form, operations, cancel)).await
    }

    /// What the model, with its parameters, costs to deliver in every display mode.
    pub(crate) async fn cost(&self, req: ModelRequest) -> Result<ModelCost, EvalError> {
        let (compiler, triangles) = (self.compiler.clone(), self.triangles);
        self.pool
            .run(move |cancel| model_cost::measure(&req, &*compiler.prepare(&req, cancel)?, cancel, triangles))
            .await
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_burst_of_requests_through_the_pool_shares_one_compile() {
        let limits = ServerLimits { workers: 8, queue: 8, ..ServerLimits::default() };
        let eval = Arc::new(Evaluation::new(&limits));
        let source = "-- @param a[1] r 1..5 = 3\nball(x[3], a[1]) { ball = a[1] - sqrt(x[1]^2 + x[2]^2 + x[3]^2); }";
        let req = ModelRequest::new(source.to_string(), Some(vec![2.0]), None, limits.source_bytes).unwrap();
        let burst: Vec<_> = (0..8)
            .map(|_| {
                let (eval, req) = (eval.clone(), req.clone());
                tokio::spawn(async move { eval.prepare(req).await.unwrap() })
            })
            .collect();
        let mut models = Vec::new();
        for request in burst {
            models.push(request.await.unwrap());
        }
        assert!(models.iter().all(|m| Arc::ptr_eq(m, &models[0])), "more than one compile");
        // A mesh of the same model takes the compiled one and keeps it.
        let over = MeshBox::new(8, None).unwrap();
        let triangles = eval.mesh(req.clone(), over, |mesh| Ok(mesh.triangle_count())).await.unwrap();
        assert!(triangles > 0);
        assert!(Arc::ptr_eq(&eval.prepare(req).await.unwrap(), &models[0]));
    }
}
