//! The OpenAPI document, generated from the handlers and types. The
//! committed `openapi.yaml` is this document; a test fails when they drift
//! (regenerate with `cargo run -- openapi > openapi.yaml`).

use utoipa::OpenApi;

use super::{error, routes, types};

/// The v1 API.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "headneck",
        description = "Two-pivot head–neck linkage model over HTTP: force-rotational admittance \
(FRA) of a blow at a skull point, for injury-biomechanics research and helmet design.\n\n\
Conventions: JSON, SI units, angles in degrees in fields ending `_deg`. World frame: `x` \
horizontal (the face points to +x), `y` up, gravity −y. `c7_deg` is the lower neck link's angle \
from vertical, `oc_deg` the head's angle relative to it; counter-clockwise positive, i.e. \
positive = extension (top tipped backward). Head frame: origin at the head CoM, `y` along \
OC → CoM, `x` anterior. Errors are RFC 9457 `application/problem+json`; validation failures list \
`errors: [{field, message}]` with the JSON pointer of each field.",
        license(name = "MIT OR Apache-2.0")
    ),
    paths(
        routes::system::healthz,
        routes::system::readyz,
        routes::system::metrics,
        routes::system::openapi_yaml,
        routes::presets::presets,
        routes::admittance::admittance,
        routes::sweeps::sweeps,
        routes::profile_admittance::profile_admittance,
        routes::simulations::simulations,
        routes::simulations::kinematics_metrics,
        routes::fits::submit,
        routes::studies::activation,
        routes::jobs::list,
        routes::jobs::show,
        routes::jobs::cancel,
        routes::jobs::result_file,
    ),
    components(schemas(error::Problem, error::FieldError, types::PointSpec, types::ModelSpec, super::encoding::Format, routes::sweeps::Field, routes::fits::FitResultOut, routes::fits::ParameterOut, routes::fits::IntervalBasis, routes::fits::OtherMinimumOut, routes::sweeps::SweepJobResult, routes::studies::ActivationResponse, types::ModelChoices)),
    modifiers(&BearerOnV1, &RetryAfterOn503),
    tags(
        (name = "system", description = "Health, readiness, metrics, this document"),
        (name = "model", description = "Presets and admittances of the linkage model"),
        (name = "simulation", description = "Impact simulation and injury metrics (paper Figs. 2, 4b, 5c–e)"),
        (name = "jobs", description = "Background jobs: subject-specific fits (paper §II.C), large sweeps and large activation studies"),
        (name = "studies", description = "Posture sweeps and profile scans (paper Figs. 3, 4a, 6)"),
    )
)]
pub struct ApiDoc;

/// Every `/v1/*` operation accepts the optional bearer token
/// (`--api-token`): a `bearer` security scheme and a documented 401.
struct BearerOnV1;

impl utoipa::Modify for BearerOnV1 {
    fn modify(&self, api: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::{
            Content, Ref, ResponseBuilder,
            security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme},
        };
        let components = api.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some(
                        "Required on /v1/* only when the service runs with --api-token or \
                         --api-token-file (HEADNECK_API_TOKEN); /metrics too with \
                         --metrics-require-token.",
                    ))
                    .build(),
            ),
        );
        let unauthorized = ResponseBuilder::new()
            .description(
                "No or a wrong `Authorization: Bearer <token>` (only when a token is configured)",
            )
            .content(
                "application/problem+json",
                Content::new(Some(Ref::from_schema_name("Problem"))),
            )
            .build();
        for (path, item) in api.paths.paths.iter_mut() {
            if !path.starts_with("/v1/") {
                continue;
            }
            for op in operations(item) {
                // Open (no token configured) or the bearer token.
                op.security = Some(vec![
                    SecurityRequirement::default(),
                    SecurityRequirement::new("bearer", Vec::<String>::new()),
                ]);
                op.responses
                    .responses
                    .entry("401".to_string())
                    .or_insert_with(|| unauthorized.clone().into());
            }
        }
    }
}

/// Every operation may answer 503 (the request timeout applies to every
/// route, every route but `/healthz` answers 503 until the job store is
/// open, and a job route's store or queue may be unavailable or full);
/// each 503 carries `Retry-After` (API.md: "503 with `Retry-After`").
struct RetryAfterOn503;

impl utoipa::Modify for RetryAfterOn503 {
    fn modify(&self, api: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::{
            Content, Ref, RefOr, ResponseBuilder, Type,
            header::HeaderBuilder,
            schema::{ObjectBuilder, SchemaType},
        };
        const TIMEOUT: &str = "the request took longer than the configured \
            `--request-timeout-s` (default 60 s)";
        const CROWDED: &str = "more than `--max-in-flight` API requests \
            (default 256) are in flight, or every one of `--max-connections` \
            (default 1024) is open and the request came on a spare connection \
            (`Retry-After: 5`); the body is then not read";
        const STARTING: &str = "the service is starting and its job store \
            is not open yet (`Retry-After: 5`; a PostgreSQL job database is \
            waited for up to `--database-wait-s`, default 60 s, while \
            `/healthz` answers 200)";
        let retry_after = HeaderBuilder::new()
            .schema(Some(
                ObjectBuilder::new()
                    .schema_type(SchemaType::new(Type::Integer))
                    .minimum(Some(1.0)),
            ))
            .description(Some("Seconds to wait before retrying."))
            .build();
        for (path, item) in api.paths.paths.iter_mut() {
            for op in operations(item) {
                let entry = op.responses.responses.entry("503".to_string());
                let response = entry.or_insert_with(|| {
                    ResponseBuilder::new()
                        .description(format!(
                            "Busy: {TIMEOUT}; retry after `Retry-After` seconds"
                        ))
                        .content(
                            "application/problem+json",
                            Content::new(Some(Ref::from_schema_name("Problem"))),
                        )
                        .build()
                        .into()
                });
                if let RefOr::T(r) = response {
                    if !r.description.contains("request-timeout-s") {
                        r.description.push_str(&format!("; also when {TIMEOUT}"));
                    }
                    if path.starts_with("/v1/") && !r.description.contains(CROWDED) {
                        r.description.push_str(&format!("; also when {CROWDED}"));
                    }
                    if path != "/healthz" && !r.description.contains(STARTING) {
                        r.description.push_str(&format!("; also when {STARTING}"));
                    }
                    r.headers
                        .insert("Retry-After".to_string(), retry_after.clone().into());
                }
            }
        }
    }
}

/// The operations of a path (those this API uses).
fn operations(
    item: &mut utoipa::openapi::PathItem,
) -> impl Iterator<Item = &mut utoipa::openapi::path::Operation> {
    [
        &mut item.get,
        &mut item.post,
        &mut item.delete,
        &mut item.put,
        &mut item.patch,
    ]
    .into_iter()
    .flatten()
}

/// The document as YAML.
pub fn yaml() -> String {
    ApiDoc::openapi()
        .to_yaml()
        .expect("the OpenAPI document serialises")
}
