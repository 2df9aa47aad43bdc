//! Mutation fuzzing of every body parser through the real router: valid
//! JSON, CSV and multipart bodies, mutated byte-wise (flips, insertions,
//! deletions, duplications, truncation, huge or NaN-like numbers) from a
//! fixed seed. Every answer must be a 2xx, or a 4xx problem+json — never a
//! 5xx or a panic. (`cargo fuzz` needs a nightly toolchain this project
//! cannot assume; this stable, deterministic loop runs in every `cargo
//! test`.)

mod common;

use axum::{body::Body, http::Request};
use common::{app_with, send};
use headneck::config::Limits;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// Mutations per seed body.
const ROUNDS: usize = 1500;

fn mutate(rng: &mut ChaCha8Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    let n = 1 + (rng.next_u32() % 4) as usize;
    for _ in 0..n {
        let len = b.len().max(1);
        let at = (rng.next_u32() as usize) % len;
        match rng.next_u32() % 9 {
            0 => {
                if let Some(x) = b.get_mut(at) {
                    *x ^= 1 << (rng.next_u32() % 8);
                }
            }
            1 => b.insert(at.min(b.len()), (rng.next_u32() % 256) as u8),
            2 => {
                let end = (at + 1 + (rng.next_u32() % 16) as usize).min(b.len());
                b.drain(at.min(end)..end);
            }
            3 => {
                let end = (at + 1 + (rng.next_u32() % 32) as usize).min(b.len());
                let chunk = b[at.min(end)..end].to_vec();
                let pos = at.min(b.len());
                b.splice(pos..pos, chunk);
            }
            4 => b.truncate(at),
            5 | 6 => {
                // Replace a digit run by an extreme number.
                let tokens: [&[u8]; 8] = [
                    b"1e400",
                    b"-1e400",
                    b"1e308",
                    b"-0",
                    b"99999999999999999999",
                    b"NaN",
                    b"\"Infinity\"",
                    b"5e-324",
                ];
                let t = tokens[(rng.next_u32() % 8) as usize];
                if let Some(start) = (at..b.len()).find(|&i| b[i].is_ascii_digit()) {
                    let end = (start..b.len())
                        .find(|&i| !(b[i].is_ascii_digit() || b[i] == b'.'))
                        .unwrap_or(b.len());
                    b.splice(start..end, t.iter().copied());
                }
            }
            7 => {
                let tokens: [&[u8]; 6] = [b"null", b"[]", b"{}", b"\"x\"", b"true", b"[[[[[["];
                let t = tokens[(rng.next_u32() % 6) as usize];
                let pos = at.min(b.len());
                b.splice(pos..pos, t.iter().copied());
            }
            _ => {
                if let Some(x) = b.get_mut(at) {
                    let punct = b",:[]{}\"\\\n0-e.";
                    *x = punct[(rng.next_u32() as usize) % punct.len()];
                }
            }
        }
    }
    b
}

async fn check(app: &axum::Router, path: &str, content_type: &str, body: Vec<u8>) {
    let shown = String::from_utf8_lossy(&body[..body.len().min(300)]).into_owned();
    let r = send(
        app,
        Request::post(path)
            .header("content-type", content_type)
            .body(Body::from(body))
            .unwrap(),
    )
    .await;
    let s = r.status.as_u16();
    assert!(s < 500, "{path}: {s} for body {shown:?}: {}", r.text());
    if s >= 400 {
        assert_eq!(
            r.content_type, "application/problem+json",
            "{path}: {s} for body {shown:?}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mutated_bodies_never_fail_the_server() {
    // Small limits keep every accepted mutation cheap.
    let app = app_with(Limits {
        max_grid_cells: 20_000,
        max_job_grid_cells: 20_000,
        max_samples: 20_000,
        max_sim_seconds: 0.5,
        max_integrator_steps: 50_000,
        max_batch: 1000,
        max_queued: 100_000,
        ..Limits::default()
    });
    let csv = "t,angular_velocity,angular_acceleration,linear_acceleration\n\
               0,0,0,0\n0.001,0.5,10,2\n0.002,1.0,12,3\n0.003,1.2,5,1\n";
    let multipart = concat!(
        "--XyZ\r\nContent-Disposition: form-data; name=\"trial\"; filename=\"a.csv\"\r\n",
        "Content-Type: text/csv\r\n\r\n",
        "t,force_x,force_y,angular_velocity\n0,0,0,0\n0.01,-100,0,0.1\n0.02,0,0,0.3\n",
        "\r\n--XyZ\r\nContent-Disposition: form-data; name=\"settings\"\r\n\r\n",
        "{\"seed\": 3, \"options\": {\"generations\": 1, \"population\": 8}}\r\n--XyZ--\r\n"
    );
    let seeds: Vec<(&str, &str, String)> = vec![
        ("/v1/admittance", "application/json",
         r#"{"model":{"preset":"human","head_mass":4.5},"cases":[{"configuration":{"c7_deg":5,"oc_deg":-3},"point":{"x":0.09,"y":-0.07},"direction":[-1,0]},{"configuration":{"c7_deg":0,"oc_deg":0},"point":{"landmark":"chin"}}]}"#.into()),
        ("/v1/sweeps", "application/json",
         r#"{"c7_deg":{"from":-10,"to":10,"steps":5},"oc_deg":{"from":-10,"to":10,"steps":4},"contact":{"plane":{"normal":[-1,0]}}}"#.into()),
        ("/v1/profile-admittance", "application/json",
         r#"{"configuration":{"c7_deg":0,"oc_deg":0},"profile":[[0.08,0.05],[0.09,0.0],[0.085,-0.08]],"direction":[-1,0],"samples":5}"#.into()),
        ("/v1/simulations", "application/json",
         r#"{"joints":{"subject":2,"activation":0.5},"force":{"type":"half_sine","peak":150,"duration":0.01,"start":0.002},"point":{"landmark":"chin"},"duration":0.03,"sample_rate":1000}"#.into()),
        ("/v1/simulations", "application/json",
         r#"{"joints":{"k_c7":20,"k_oc":30,"b_c7":2,"b_oc":3},"force":{"type":"trace","t":[0,0.01,0.02],"fx":[0,-100,0],"fy":[0,10,0]},"duration":0.03,"sample_rate":500}"#.into()),
        ("/v1/kinematics/metrics", "application/json",
         r#"{"t":[0,0.001,0.002,0.003],"angular_velocity":[0,0.5,1.0,1.2],"angular_acceleration":[0,10,12,5],"linear_acceleration":[0,2,3,1]}"#.into()),
        ("/v1/kinematics/metrics", "text/csv", csv.into()),
        ("/v1/studies/activation", "application/json",
         r#"{"impulse":6,"durations":[0.01],"levels":[0,1],"subjects":[1]}"#.into()),
        ("/v1/fits", "application/json",
         r#"{"trials":[{"force":{"type":"half_sine","peak":150,"duration":0.01},"measured":{"t":[0,0.005,0.01],"angular_velocity":[0,0.1,0.3]}}],"seed":2,"options":{"generations":1,"population":8}}"#.into()),
        ("/v1/fits", "multipart/form-data; boundary=XyZ", multipart.into()),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(20261213);
    let mut tried = 0;
    for (path, ct, seed) in &seeds {
        // The seed body itself is valid.
        let r = send(
            &app,
            Request::post(*path)
                .header("content-type", *ct)
                .body(Body::from(seed.clone()))
                .unwrap(),
        )
        .await;
        assert!(
            r.status.is_success(),
            "{path} seed: {} {}",
            r.status,
            r.text()
        );
        for _ in 0..ROUNDS {
            check(&app, path, ct, mutate(&mut rng, seed.as_bytes())).await;
            tried += 1;
        }
    }
    eprintln!("fuzz: {tried} mutated bodies, no 5xx");
}
