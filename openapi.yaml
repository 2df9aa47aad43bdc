openapi: 3.1.0
info:
  title: headneck
  description: |-
    Two-pivot head–neck linkage model over HTTP: force-rotational admittance (FRA) of a blow at a skull point, for injury-biomechanics research and helmet design.

    Conventions: JSON, SI units, angles in degrees in fields ending `_deg`. World frame: `x` horizontal (the face points to +x), `y` up, gravity −y. `c7_deg` is the lower neck link's angle from vertical, `oc_deg` the head's angle relative to it; counter-clockwise positive, i.e. positive = extension (top tipped backward). Head frame: origin at the head CoM, `y` along OC → CoM, `x` anterior. Errors are RFC 9457 `application/problem+json`; validation failures list `errors: [{field, message}]` with the JSON pointer of each field.
  license:
    name: MIT OR Apache-2.0
  version: 0.1.0
paths:
  /healthz:
    get:
      tags:
      - system
      summary: 'Liveness: the process answers.'
      operationId: healthz
      responses:
        '200':
          description: The process is alive (also while the job store opens at start, when every other route answers 503)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        '503':
          description: 'Busy: the request took longer than the configured `--request-timeout-s` (default 60 s); retry after `Retry-After` seconds'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /metrics:
    get:
      tags:
      - system
      summary: |-
        Prometheus text exposition: `headneck_http_requests_total` and
        `headneck_http_request_duration_seconds` (histogram) by method, route
        and status; `headneck_http_requests_in_flight`,
        `headneck_http_requests_shed_total` (refused beyond `--max-in-flight`,
        or on a spare connection beyond `--max-connections`)
        and `headneck_http_connections_open`; `headneck_jobs_queued`,
        `headneck_jobs_running`, `headneck_jobs_submitted_total` and
        `headneck_job_duration_seconds` by kind and outcome;
        `headneck_integrator_steps_total`; `headneck_sweep_cells_total`;
        `headneck_computations_running` (holding a `--max-concurrent` slot) and
        `headneck_computations_stopped_total` (ended early because their
        request was abandoned: timed out, or the client went away).
      operationId: metrics
      responses:
        '200':
          description: Prometheus text format
          content:
            text/plain:
              schema:
                type: string
        '503':
          description: 'Busy: the request took longer than the configured `--request-timeout-s` (default 60 s); retry after `Retry-After` seconds; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /openapi.yaml:
    get:
      tags:
      - system
      summary: This document.
      operationId: openapi_yaml
      responses:
        '200':
          description: The OpenAPI 3.1 document
          content:
            application/yaml:
              schema:
                type: string
        '503':
          description: 'Busy: the request took longer than the configured `--request-timeout-s` (default 60 s); retry after `Retry-After` seconds; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /readyz:
    get:
      tags:
      - system
      summary: 'Readiness: the job store answers (and the SQLite store''s directory is writable).'
      description: |-
        A PostgreSQL store keeps nothing in the data directory, so a read-only
        file system does not make the service unready.
      operationId: readyz
      responses:
        '200':
          description: Ready to serve
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        '503':
          description: 'The data directory is not usable or the job store (SQLite or PostgreSQL) does not answer; also when the request took longer than the configured `--request-timeout-s` (default 60 s); also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
  /v1/admittance:
    post:
      tags:
      - model
      summary: FRA, FLA and ratio at head points in given postures.
      operationId: admittance
      parameters:
      - name: format
        in: query
        description: |-
          Encoding: `json` only (the default). Another is a 422, and an
          `Accept` that refuses JSON a 406, rather than a JSON body the
          caller did not ask for.
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/AdmittanceRequest'
        required: true
      responses:
        '200':
          description: One result per case, in order
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/AdmittanceResponse'
        '400':
          description: Body is not valid JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: The `Accept` header refuses JSON, the only encoding here
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the size limit
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: 'Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid values; `errors` names each field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'Busy: the request took longer than the configured `--request-timeout-s` (default 60 s); retry after `Retry-After` seconds; also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/fits:
    post:
      tags:
      - jobs
      summary: Submit a fit; answers 202 with the job and its `Location`.
      operationId: submit
      parameters:
      - name: format
        in: query
        description: |-
          Encoding: `json` only (the default). Another is a 422, and an
          `Accept` that refuses JSON a 406, rather than a JSON body the
          caller did not ask for.
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      requestBody:
        description: JSON, or `multipart/form-data` with one part named `trial` per CSV file (columns `t,force_x,force_y,angular_velocity`, separated by commas, tabs or semicolons as the header row is, numbers with a decimal point; the force columns become a trace force) and an optional part `settings` holding the JSON fields other than `trials`. Errors in a CSV part name its column (`/trials/0/angular_velocity`; `force_x` for both force columns) and the cell where one is at fault (`/trials/0/t/5`, the message giving the file's line, blank lines and the header counted).
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/FitRequest'
          multipart/form-data:
            schema:
              type: string
        required: true
      responses:
        '202':
          description: Queued; poll `Location` (`GET /v1/jobs/{id}`)
          headers:
            Location:
              schema:
                type: string
              description: The job's URL
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobOut'
        '400':
          description: Body not parseable
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: The `Accept` header refuses JSON, the only encoding here
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the size limit
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: 'Content-Type not JSON or multipart, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid values; `errors` names each field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'The job queue is full; retry after `Retry-After` seconds; also when the request took longer than the configured `--request-timeout-s` (default 60 s); also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs:
    get:
      tags:
      - jobs
      summary: List jobs, newest first.
      operationId: list
      parameters:
      - name: status
        in: query
        description: Only jobs in this state.
        required: false
        schema:
          type: string
      - name: limit
        in: query
        description: Page size, 1–1000 (default 50).
        required: false
        schema:
          type: integer
          format: int64
      - name: offset
        in: query
        description: Jobs to skip (default 0).
        required: false
        schema:
          type: integer
          format: int64
      - name: format
        in: query
        description: 'Encoding: `json` only (the default).'
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      responses:
        '200':
          description: A page of jobs
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobList'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: The `Accept` header refuses JSON, the only encoding here
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Bad status, limit, offset or format
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'The job store (SQLite or PostgreSQL) is unavailable; retry after `Retry-After` seconds; also when the request took longer than the configured `--request-timeout-s` (default 60 s); also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}:
    get:
      tags:
      - jobs
      summary: One job, with its progress, and its result when done.
      operationId: show
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      - name: format
        in: query
        description: |-
          Encoding: `json` only (the default). Another is a 422, and an
          `Accept` that refuses JSON a 406, rather than a JSON body the
          caller did not ask for.
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      responses:
        '200':
          description: The job
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobOut'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: The `Accept` header refuses JSON, the only encoding here
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: '`?format` other than `json`, or an unknown query parameter'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'The job store (SQLite or PostgreSQL) is unavailable; retry after `Retry-After` seconds; also when the request took longer than the configured `--request-timeout-s` (default 60 s); also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
    delete:
      tags:
      - jobs
      summary: Cancel a queued job at once or a running one within a second.
      operationId: cancel
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      - name: format
        in: query
        description: |-
          Encoding: `json` only (the default). Another is a 422, and an
          `Accept` that refuses JSON a 406, rather than a JSON body the
          caller did not ask for.
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      responses:
        '200':
          description: The job, now cancelled
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobOut'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: The `Accept` header refuses JSON, the only encoding here
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has already finished
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: '`?format` other than `json`, or an unknown query parameter'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'The job store (SQLite or PostgreSQL) is unavailable; retry after `Retry-After` seconds; also when the request took longer than the configured `--request-timeout-s` (default 60 s); also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/result/{file}:
    get:
      tags:
      - jobs
      summary: |-
        A result file of a finished job (sweep jobs: `fra.npy`, `fla.npy`,
        `ratio.npy`, and `contact.npy` in plane mode).
      operationId: result_file
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      - name: file
        in: path
        description: '`fra.npy`, `fla.npy`, `ratio.npy` or (plane contact) `contact.npy`'
        required: true
        schema:
          type: string
      responses:
        '200':
          description: 'NumPy `.npy`, `<f8`: shape `[c7 steps, oc steps]`, or for `contact.npy` `[c7 steps, oc steps, 2]` (each cell''s contact point `[x, y]`, head frame, m)'
          content:
            application/octet-stream:
              schema:
                type: array
                items:
                  type: integer
                  format: int32
                  minimum: 0
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job or file
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has not succeeded
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'The job store (SQLite or PostgreSQL) is unavailable; retry after `Retry-After` seconds; also when the request took longer than the configured `--request-timeout-s` (default 60 s); also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/kinematics/metrics:
    post:
      tags:
      - simulation
      summary: Injury metrics of measured kinematics.
      operationId: kinematics_metrics
      parameters:
      - name: format
        in: query
        description: |-
          Encoding: `json` only (the default). Another is a 422, and an
          `Accept` that refuses JSON a 406, rather than a JSON body the
          caller did not ask for.
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      requestBody:
        description: 'JSON, or `text/csv` with a header row naming the columns: `t` and any of `angular_velocity`, `angular_acceleration`, `linear_acceleration_x` + `linear_acceleration_y` or `linear_acceleration`; one row per sample. Separated by commas, tabs or semicolons (taken from the header row); numbers with a decimal point.'
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/KinematicsRequest'
          text/csv:
            schema:
              type: string
        required: true
      responses:
        '200':
          description: The metrics object, each metric present when its inputs are
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MetricsOut'
        '400':
          description: Body is not valid JSON or CSV
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: The `Accept` header refuses JSON, the only encoding here
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the size limit
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: 'Content-Type is neither JSON nor CSV, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid values; `errors` names each field (for CSV, `/column/k`, k the sample index from 0, the message giving the line in the file)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'Busy: the request took longer than the configured `--request-timeout-s` (default 60 s); retry after `Retry-After` seconds; also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/presets:
    get:
      tags:
      - model
      summary: Built-in models, subjects, defaults and limits.
      operationId: presets
      parameters:
      - name: format
        in: query
        description: |-
          Encoding: `json` only (the default). Another is a 422, and an
          `Accept` that refuses JSON a 406, rather than a JSON body the
          caller did not ask for.
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      responses:
        '200':
          description: Presets
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PresetsResponse'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: The `Accept` header refuses JSON, the only encoding here
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: '`?format` other than `json`, or an unknown query parameter'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'Busy: the request took longer than the configured `--request-timeout-s` (default 60 s); retry after `Retry-After` seconds; also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/profile-admittance:
    post:
      tags:
      - studies
      summary: FRA, FLA and ratio along a head profile.
      operationId: profile_admittance
      parameters:
      - name: format
        in: query
        description: |-
          Encoding (else by `Accept`; default JSON): `json`, `csv` (one row
          per point) or `svg` (the outline with a line per point, length
          ∝ |FRA|, colour = sign).
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ProfileRequest'
        required: true
      responses:
        '200':
          description: 'Admittance along the profile. CSV columns: `arc_length,head_x,head_y,world_x,world_y,fra,fla,ratio`.'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ProfileResponse'
            text/csv:
              schema:
                type: string
            image/svg+xml:
              schema:
                type: string
        '400':
          description: Body is not valid JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: No offered encoding is acceptable
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the size limit
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: 'Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid values; `errors` names each field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'Busy: the request took longer than the configured `--request-timeout-s` (default 60 s); retry after `Retry-After` seconds; also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/simulations:
    post:
      tags:
      - simulation
      summary: Simulate an impact.
      description: |-
        The linkage has no joint limits or end stops (linear springs): a
        severe load carries the angles past any physiological range, where
        the motion is no longer a neck's (subject 1 relaxed under the paper's
        3000 N / 25 ms half-sine passes 180° at C7). `peaks.c7_deg` and
        `peaks.oc_deg` give the largest excursions.
      operationId: simulations
      parameters:
      - name: format
        in: query
        description: |-
          Encoding (else by `Accept`; default JSON): `json`, `csv` (one row
          per sample), `svg` or `png` (angular velocity and acceleration over
          time with the force shaded).
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SimulationRequest'
        required: true
      responses:
        '200':
          description: 'The sampled response. CSV columns: `t,c7_deg,oc_deg,torso_x,angular_velocity,angular_acceleration,linear_acceleration_x,linear_acceleration_y,force_x,force_y`. `linear_acceleration` is the head CoM''s kinematic acceleration in the world frame, without gravity: to compare with an accelerometer, add `[0, g]` and rotate into the sensor''s axes.'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SimulationResponse'
            text/csv:
              schema:
                type: string
            image/svg+xml:
              schema:
                type: string
            image/png:
              schema:
                type: array
                items:
                  type: integer
                  format: int32
                  minimum: 0
        '400':
          description: Body is not valid JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: No offered encoding is acceptable
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the size limit
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: 'Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid values, or over the sample, step or time limits; `errors` names each field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'Busy: the request took longer than the configured `--request-timeout-s` (default 60 s); retry after `Retry-After` seconds; also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/studies/activation:
    post:
      tags:
      - studies
      summary: |-
        Peak head kinematics over impact durations and activation levels,
        averaged over subjects (paper Fig. 5a/b). Each impact is a half-sine of
        the given impulse from t = 0, simulated to 150 ms after its end at
        10 kHz, preload on.
      operationId: activation
      parameters:
      - name: format
        in: query
        description: |-
          Encoding: `json` only (the default). Another is a 422, and an
          `Accept` that refuses JSON a 406, rather than a JSON body the
          caller did not ask for.
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ActivationRequest'
        required: true
      responses:
        '200':
          description: The study
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ActivationResponse'
        '202':
          description: 'More than 200 simulations: queued as an `activation_study` job (result: the same object)'
          headers:
            Location:
              schema:
                type: string
              description: The job's URL
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobOut'
        '400':
          description: Body is not valid JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: The `Accept` header refuses JSON, the only encoding here
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the size limit
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: 'Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid values; `errors` names each field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'Job queue full; also when the request took longer than the configured `--request-timeout-s` (default 60 s); also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/sweeps:
    post:
      tags:
      - studies
      summary: FRA, FLA and ratio over a grid of postures.
      operationId: sweeps
      parameters:
      - name: format
        in: query
        description: |-
          Encoding (else by `Accept`; default JSON): `json`, `csv` (long
          form, one row per cell), `npy` (one grid, shape `[c7 steps, oc
          steps]`), `svg` or `png` (heatmap of one grid).
        required: false
        schema:
          $ref: '#/components/schemas/Format'
      - name: field
        in: query
        description: 'Grid for `npy`, `svg`, `png`: `fra` (default), `fla`, `ratio`.'
        required: false
        schema:
          $ref: '#/components/schemas/Field'
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SweepRequest'
        required: true
      responses:
        '200':
          description: 'The grids. JSON: `SweepResponse`; CSV: `c7_deg,oc_deg,fra,fla,ratio[,contact_x,contact_y]` one row per cell (ratio empty where FLA = 0); NPY: `<f8` array of shape `[c7 steps, oc steps]` of `?field` (NaN where undefined); SVG/PNG: a heatmap of `?field` with the min/max |FRA| cells marked.'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SweepResponse'
            text/csv:
              schema:
                type: string
            application/octet-stream:
              schema:
                type: array
                items:
                  type: integer
                  format: int32
                  minimum: 0
            image/svg+xml:
              schema:
                type: string
            image/png:
              schema:
                type: array
                items:
                  type: integer
                  format: int32
                  minimum: 0
        '202':
          description: 'Over `--max-grid-cells` (and within `--max-job-grid-cells`): queued as a `sweep` job, answered as JSON; its result lists the grids as `.npy` files. Asked with another `?format` such a grid is a 422 on `?format`, and with an `Accept` refusing JSON a 406, never JSON in the place of what was asked'
          headers:
            Location:
              schema:
                type: string
              description: The job's URL
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobOut'
        '400':
          description: Body is not valid JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: 'No or a wrong `Authorization: Bearer <token>` (only when a token is configured)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '406':
          description: 'No offered encoding is acceptable (for a grid run as a job: the Accept refuses JSON)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the size limit
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: 'Content-Type is not JSON, or the body is content-encoded (send it uncompressed; that answer carries `Accept-Encoding: identity`)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid values (including grids over the job limit); `errors` names each field
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: 'Job queue full (large grids); also when the request took longer than the configured `--request-timeout-s` (default 60 s); also when more than `--max-in-flight` API requests (default 256) are in flight, or every one of `--max-connections` (default 1024) is open and the request came on a spare connection (`Retry-After: 5`); the body is then not read; also when the service is starting and its job store is not open yet (`Retry-After: 5`; a PostgreSQL job database is waited for up to `--database-wait-s`, default 60 s, while `/healthz` answers 200)'
          headers:
            Retry-After:
              schema:
                type: integer
                minimum: 1
              description: Seconds to wait before retrying.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
components:
  schemas:
    ActivationRequest:
      type: object
      description: Request of `POST /v1/studies/activation`.
      required:
      - impulse
      - durations
      properties:
        direction:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: Force direction (default `[-1, 0]`).
        durations:
          type: array
          items:
            type: number
            format: double
          description: Impact durations, s (1–100 of them, each in (0, 1]).
        impulse:
          type: number
          format: double
          description: |-
            Impulse of every impact, N·s (> 0; with each duration, the
            half-sine's peak `π·impulse / (2·duration)` at most 1e9 N).
        initial:
          oneOf:
          - $ref: '#/components/schemas/ConfigurationSpec'
            description: Posture before impact (default upright).
          - type: 'null'
        levels:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: Activation levels in [0, 1] (default `[0, 1]`; at most 21).
        model:
          oneOf:
          - $ref: '#/components/schemas/ModelSpec'
            description: 'The model (default `{"preset": "human"}`).'
          - type: 'null'
        point:
          oneOf:
          - $ref: '#/components/schemas/PointSpec'
            description: Point of application (default the head CoM).
          - type: 'null'
        subjects:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/SubjectEntry'
          description: |-
            Subjects: numbers 1–5 of Table II, or `{"relaxed": <joints>,
            "tensed": <joints>}` pairs, each side explicit values or
            `{"subject", "activation"}` (default: all five), each once (a
            repeat would count twice in the means).
      additionalProperties: false
    ActivationResponse:
      type: object
      description: Response of `POST /v1/studies/activation` (and the job's result).
      required:
      - durations
      - levels
      - peak_angular_velocity
      - peak_angular_acceleration
      - reduction_velocity
      - reduction_acceleration
      - subjects
      - simulations
      - settings
      properties:
        durations:
          type: array
          items:
            type: number
            format: double
          description: Durations, s.
        levels:
          type: array
          items:
            type: number
            format: double
          description: Activation levels.
        peak_angular_acceleration:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: '`[level][duration]`: the same for |α|, rad/s².'
        peak_angular_velocity:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: |-
            `[level][duration]`: mean over subjects of the largest |ω| from the
            impact's start to 150 ms after its end, rad/s.
        reduction_acceleration:
          type: array
          items:
            type:
            - number
            - 'null'
            format: double
          description: The same for |α|, %.
        reduction_velocity:
          type: array
          items:
            type:
            - number
            - 'null'
            format: double
          description: |-
            Per duration: mean over subjects of each subject's relaxed → tensed
            (activation 0 → 1, whatever `levels` holds) reduction of the |ω|
            peak, % (positive: activation lowered it);
            `null` where a relaxed peak is zero (an impulse too small to move
            the head in floating point), so the ratio is undefined.
        settings:
          $ref: '#/components/schemas/ModelChoices'
          description: |-
            Model choices of every simulation (the preload always holds the
            initial posture; 10 kHz samples, to 150 ms after each pulse).
        simulations:
          type: integer
          description: Simulations run.
          minimum: 0
        subjects:
          type: integer
          description: Subjects used.
          minimum: 0
    AdmittanceCase:
      type: object
      description: One admittance evaluation.
      required:
      - configuration
      - point
      properties:
        configuration:
          $ref: '#/components/schemas/ConfigurationSpec'
          description: Posture.
        direction:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: |-
            Force direction `[ux, uy]`, world frame, normalised by the service;
            default `[-1, 0]` (pushing the head backward).
        point:
          $ref: '#/components/schemas/PointSpec'
          description: Point of application, fixed on the head.
      additionalProperties: false
    AdmittanceRequest:
      type: object
      description: Request of `POST /v1/admittance`.
      required:
      - cases
      properties:
        cases:
          type: array
          items:
            $ref: '#/components/schemas/AdmittanceCase'
          description: |-
            Cases, answered in order; at most the server's `max_batch`
            (`GET /v1/presets`, default 100 000).
        model:
          oneOf:
          - $ref: '#/components/schemas/ModelSpec'
            description: 'The model (default `{"preset": "human"}`).'
          - type: 'null'
      additionalProperties: false
    AdmittanceResponse:
      type: object
      description: Response of `POST /v1/admittance`.
      required:
      - results
      properties:
        results:
          type: array
          items:
            $ref: '#/components/schemas/AdmittanceResult'
          description: One result per case, in case order.
    AdmittanceResult:
      type: object
      description: Admittances of one case (MODEL.md §4; paper eqs. 13–16).
      required:
      - fra
      - fla
      - lambda_vw
      - lambda_v
      - point_world
      - point_head
      - direction
      - com_admittance
      - com_fla
      properties:
        com_admittance:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: |-
            Head-CoM linear admittance `J_com M⁻¹ J_vᵀ`, m/s² per N: the CoM
            acceleration per unit force at the point (kinematic, world frame).
        com_fla:
          type: number
          format: double
          description: '`‖J_com M⁻¹ J_vᵀ u‖`, m/s² per N.'
        direction:
          type: array
          items:
            type: number
            format: double
          description: The unit force direction used, world frame.
        fla:
          type: number
          format: double
          description: Force-linear admittance `‖Λ_v u‖`, m/s² per N.
        fra:
          type: number
          format: double
          description: |-
            Force-rotational admittance `u·Λ_vw`, rad/s² per N, signed:
            positive tips the head backward (counter-clockwise, extension).
        lambda_v:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: '`Λ_v = J_v M⁻¹ J_vᵀ`, m/s² per N, rows and columns in world `x, y`.'
        lambda_vw:
          type: array
          items:
            type: number
            format: double
          description: '`Λ_vw = J_v M⁻¹ J_wᵀ`, rad/s² per N of each world force component.'
        point_head:
          type: array
          items:
            type: number
            format: double
          description: Head-frame position of the point, m.
        point_world:
          type: array
          items:
            type: number
            format: double
          description: World position of the point, m, C7 at the origin (torso at x = 0).
        ratio:
          type:
          - number
          - 'null'
          format: double
          description: |-
            `|fra| / fla`, rad/m; `null` when `fla` is 0 (the force meets a
            direction in which the chain cannot move, e.g. a vertical force on
            the upright column, where `fra` is 0 too).
    BoundsSpec:
      type: object
      description: Search bounds.
      properties:
        b:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: |-
            Damping bounds `[lo, hi]`, N·m·s/rad (default `[0, 30]`; `hi` at
            most 1e9).
        k:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: |-
            Stiffness bounds `[lo, hi]`, N·m/rad (default `[0, 1000]`; `hi` at
            most 1e9, as any joint value).
      additionalProperties: false
    CellValue:
      type: object
      description: A cell of the grid and its value.
      required:
      - c7_deg
      - oc_deg
      - fra
      - fla
      properties:
        c7_deg:
          type: number
          format: double
          description: C7 angle, degrees.
        contact:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: 'Plane mode: the contact point, head frame, m.'
        fla:
          type: number
          format: double
          description: FLA there, m/s² per N.
        fra:
          type: number
          format: double
          description: FRA there, rad/s² per N (signed).
        oc_deg:
          type: number
          format: double
          description: OC angle, degrees.
        ratio:
          type:
          - number
          - 'null'
          format: double
          description: Ratio there, rad/m.
    ConfigurationSpec:
      type: object
      description: A head–neck posture. Torso at `x = 0`.
      required:
      - c7_deg
      - oc_deg
      properties:
        c7_deg:
          type: number
          format: double
          description: |-
            C7 angle `θ`, degrees in [-180, 180]: lower link from vertical,
            positive tips its top backward (extension).
        oc_deg:
          type: number
          format: double
          description: |-
            OC angle `φ`, degrees in [-180, 180], relative to the lower link,
            positive = extension.
      additionalProperties: false
    ContactSpec:
      type: object
      description: |-
        Where the force acts: `{"point": <point>}` (fixed on the head) or
        `{"plane": {"normal"}, "profile"?}` (in each cell, the profile vertex
        deepest toward the plane: minimum `p_world · n`, the first on ties).
      properties:
        plane:
          oneOf:
          - $ref: '#/components/schemas/PlaneSpec'
            description: A plane.
          - type: 'null'
        point:
          oneOf:
          - $ref: '#/components/schemas/PointSpec'
            description: A fixed head point.
          - type: 'null'
        profile:
          oneOf:
          - $ref: '#/components/schemas/ProfileSpec'
            description: |-
              Plane mode: candidate contact points (default: the model preset's
              built-in profile, `human_face` or `woodpecker_beak`).
          - type: 'null'
      additionalProperties: false
    Defaults:
      type: object
      description: Defaults applied when a request omits a field.
      required:
      - model
      - direction
      - point
      - activation
      properties:
        activation:
          type: number
          format: double
          description: Muscle activation with `subject`.
        direction:
          type: array
          items:
            type: number
            format: double
          description: 'Force direction, world frame: a blow from the front.'
        model:
          type: string
          description: Model preset.
        point:
          type: string
          description: Head point.
    Field:
      type: string
      description: Grid whose values an NPY, SVG or PNG response carries.
      enum:
      - fra
      - fla
      - ratio
    FieldError:
      type: object
      description: One invalid field of a request.
      required:
      - field
      - message
      properties:
        field:
          type: string
          description: |-
            JSON pointer (RFC 6901) of the field in the request body, e.g.
            `/cases/3/direction`; `""` (RFC 6901's pointer to the whole
            document) for the body as a whole; for query parameters `?name`.
        message:
          type: string
          description: What is wrong with it.
    FitOptionsSpec:
      type: object
      description: Optimiser budget (optional).
      properties:
        generations:
          type:
          - integer
          - 'null'
          format: int64
          description: Most generations, 1–1000 (default 30).
        local_starts:
          type:
          - integer
          - 'null'
          format: int64
          description: |-
            Further starts of the local stage, 0–32: the best candidates of the
            initial population, each refined by Levenberg–Marquardt as the
            global stage's best is; the lowest cost wins, and the other minima
            reached are reported (`other_minima`). Default: one per 120
            evaluations the global stage may spend (`population ×
            (generations + 1)`), at most 8 — 8 at the default budget, 1 at
            population 16 over 12 generations — since a start costs about 130
            evaluations and a small budget is chosen to be cheap.
        population:
          type:
          - integer
          - 'null'
          format: int64
          description: Candidates per generation, 8–256 (default 32).
      additionalProperties: false
    FitRequest:
      type: object
      description: Request of `POST /v1/fits`.
      required:
      - trials
      properties:
        bounds:
          oneOf:
          - $ref: '#/components/schemas/BoundsSpec'
            description: Search bounds.
          - type: 'null'
        gravity_preload:
          type:
          - boolean
          - 'null'
          description: Hold the initial posture against gravity (default true).
        initial:
          oneOf:
          - $ref: '#/components/schemas/ConfigurationSpec'
            description: Posture at the start of every trial (default upright).
          - type: 'null'
        model:
          oneOf:
          - $ref: '#/components/schemas/ModelSpec'
            description: 'The model (default `{"preset": "human"}`).'
          - type: 'null'
        options:
          oneOf:
          - $ref: '#/components/schemas/FitOptionsSpec'
            description: Optimiser budget.
          - type: 'null'
        point:
          oneOf:
          - $ref: '#/components/schemas/PointSpec'
            description: Point of application of every load (default the head CoM).
          - type: 'null'
        seed:
          type:
          - integer
          - 'null'
          format: int64
          description: |-
            Seed of the global stage (default 1): the same request and seed give
            the same result. An integer from 0 to 2⁵³ − 1 = 9 007 199 254 740 991,
            so that it reads exactly in every JSON parser (JavaScript's numbers
            are doubles) and the answer's `seed` is the one sent.
          maximum: 9007199254740991
          minimum: 0
        trials:
          type: array
          items:
            $ref: '#/components/schemas/FitTrialSpec'
          description: Trials of one activation level, 1–20.
      additionalProperties: false
    FitResultOut:
      type: object
      description: Result of a fit job.
      required:
      - joints
      - vaf
      - mean_vaf
      - cost
      - evaluations
      - interval_evaluations
      - generations
      - elapsed_s
      - parameters
      - seed
      - method
      - settings
      - intervals
      - local_starts
      - other_minima
      properties:
        cost:
          type: number
          format: double
          description: '`Σ (ω_sim − ω_exp)²` over all trials, (rad/s)².'
        elapsed_s:
          type: number
          format: double
          description: Wall time of the fit, s.
        evaluations:
          type: integer
          description: |-
            Objective evaluations (each simulates every trial), the intervals'
            included.
          minimum: 0
        generations:
          type: integer
          description: Generations of the global stage.
          minimum: 0
        integration_error_rms:
          type:
          - number
          - 'null'
          format: double
          description: |-
            RMS over every sample of the integrator's error in the angular
            velocity at the optimum, rad/s: the change when the trials are
            re-simulated at 1/100 of the tolerances. `null` if that
            re-simulation failed or `intervals` is `bounds` (no floor was then
            applied; nor is one where `JᵀJ` is singular).
        interval_cost_rise:
          type:
          - number
          - 'null'
          format: double
          description: |-
            The rise of `cost` above the optimum's that bounds a profiled
            interval, (rad/s)²: `χ²₁(0.95) σ² N/N_eff` (see
            `parameters[].interval`; where `intervals` is `integration_error`
            the same figure, though the intervals are then the Gauss–Newton
            ones at the floor); `null` where `intervals` is `bounds`. An entry
            of `other_minima` within it of `cost` fits the data about as well
            as the optimum.
        interval_evaluations:
          type: integer
          description: |-
            Of `evaluations`, those spent on the intervals (the Jacobian, the
            finer re-simulation, the profiles, the searches about other
            minima).
          minimum: 0
        intervals:
          $ref: '#/components/schemas/IntervalBasis'
          description: |-
            How the intervals were found: `profile`, by profiling the cost (see
            `parameters[].interval`); `integration_error`, where the
            Gauss–Newton half-width is under 10× the largest shift the
            integrator's own error could cause (residuals with an RMS under
            about 5·√N_eff times `integration_error_rms`, `N_eff` the effective
            sample count: noise-free synthetic data), so that a profile's cost
            differences would be within the integrator's reach: the
            Gauss–Newton intervals, widened to that shift; or `bounds`, where
            none could be found (at most 4 samples that the parameters move,
            for the 4 parameters; a sample at rest at t = 0 is not one): every
            interval is the bounds, none determined.
        joints:
          $ref: '#/components/schemas/JointsOut'
          description: Best joint parameters.
        local_starts:
          type: integer
          description: |-
            Starts of the local stage run: the global stage's best and the
            further ones (`options.local_starts`, by default one per 120
            evaluations of the global stage's budget and at most 8; at most the
            population's candidates that simulated).
          minimum: 1
        mean_vaf:
          type: number
          format: double
          description: Mean VAF, %.
        method:
          type: string
          description: Method.
        other_minima:
          type: array
          items:
            $ref: '#/components/schemas/OtherMinimumOut'
          description: |-
            Other local minima those starts reached, lowest cost first: each
            where Levenberg–Marquardt converged, not at a corner of the bounds
            (every parameter on one), outside the optimum's intervals in some
            parameter (a minimum inside all four is not told apart from the
            optimum's), and distinct from the optimum and from each other (by
            more than 0.1 % plus 1e-8 of the bounds' span in some parameter).
            One whose `cost` is within `interval_cost_rise` of the optimum's
            fits the data about as well: the intervals are widened to hold it
            and, where `intervals` is `profile`, its region
            (`parameters[].widened`). "Outside" is judged against the intervals
            before that widening. Always empty where `intervals` is `bounds`.
        parameters:
          type: array
          items:
            $ref: '#/components/schemas/ParameterOut'
          description: Parameters with intervals and determinacy.
        seed:
          type: integer
          format: int64
          description: Seed used (at most 2⁵³ − 1).
          maximum: 9007199254740991
          minimum: 0
        settings:
          $ref: '#/components/schemas/ModelChoices'
          description: Model choices of every trial's simulation.
        vaf:
          type: array
          items:
            type: number
            format: double
          description: VAF of each trial, %.
    FitTrialSpec:
      type: object
      description: 'One trial: the load and the measured response.'
      required:
      - force
      - measured
      properties:
        direction:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: Force direction for half_sine/impulse (default `[-1, 0]`).
        force:
          $ref: '#/components/schemas/ForceSpec'
          description: The load (as in `/v1/simulations`).
        measured:
          $ref: '#/components/schemas/MeasuredSpec'
          description: The measurement.
      additionalProperties: false
    ForceSpec:
      type: object
      description: |-
        The load: `{"type": "half_sine", "peak", "duration", "start"?}`,
        `{"type": "impulse", "impulse", "duration", "start"?}` or
        `{"type": "trace", "t", "fx", "fy"}`.
      required:
      - type
      properties:
        duration:
          type:
          - number
          - 'null'
          format: double
          description: Pulse duration, s (half_sine, impulse).
        fx:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: Trace `F_x`, N, world frame (each at most 1e9 in magnitude).
        fy:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: Trace `F_y`, N, world frame (each at most 1e9 in magnitude).
        impulse:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Impulse `∫F dt`, N·s (impulse; > 0, its peak `π·impulse / (2·duration)`
            at most 1e9 N).
        peak:
          type:
          - number
          - 'null'
          format: double
          description: Peak force, N (half_sine; > 0, at most 1e9).
        start:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Pulse start, s (default 0); before the last sample (of the
            simulation, or of a fit trial's measurement), else the load would
            never act and the request is refused.
        t:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: |-
            Trace sample times, s, strictly increasing, ≥ 0, the first before
            the last sample (as `start`).
        type:
          $ref: '#/components/schemas/ForceType'
          description: Force type.
      additionalProperties: false
    ForceType:
      type: string
      description: Force type.
      enum:
      - half_sine
      - impulse
      - trace
    Format:
      type: string
      description: |-
        Response encodings. A CSV number is written as the JSON body writes it:
        the shortest decimal that reads back to the same `f64`, with an exponent
        for small and large magnitudes (`2.5e-13`, `1e16`); a cell is empty
        where its value is undefined.
      enum:
      - json
      - csv
      - npy
      - svg
      - png
    Health:
      type: object
      description: Health or readiness status.
      required:
      - status
      properties:
        status:
          type: string
          description: '`ok` when healthy or ready.'
    IntervalBasis:
      type: string
      description: How a fit's intervals were found.
      enum:
      - profile
      - integration_error
      - bounds
    JobList:
      type: object
      description: A page of jobs.
      required:
      - jobs
      - total
      - limit
      - offset
      properties:
        jobs:
          type: array
          items:
            $ref: '#/components/schemas/JobOut'
          description: Jobs, newest first.
        limit:
          type: integer
          description: Page size used.
          minimum: 0
        offset:
          type: integer
          description: Offset used.
          minimum: 0
        total:
          type: integer
          description: Jobs matching the filter.
          minimum: 0
    JobOut:
      type: object
      description: A background job.
      required:
      - id
      - kind
      - status
      - progress
      - created_at
      - attempts
      properties:
        attempts:
          type: integer
          format: int32
          description: Attempts started (a job left running by a crash is retried, at most 3 times).
          minimum: 0
        created_at:
          type: string
          description: RFC 3339, UTC.
        error:
          type:
          - string
          - 'null'
          description: The error, when failed.
        finished_at:
          type:
          - string
          - 'null'
          description: End.
        id:
          type: string
          description: Random UUID.
        kind:
          type: string
          description: |-
            Kind: `fit` (`POST /v1/fits`), `sweep` (a `POST /v1/sweeps` grid
            above `--max-grid-cells`) or `activation_study` (a
            `POST /v1/studies/activation` over its simulation limit).
        progress:
          type: number
          format: double
          description: Progress, 0–1 (per optimiser generation for fits).
        result:
          type:
          - object
          - 'null'
          description: |-
            The result, when succeeded: for a `fit`, a `FitResultOut`; for a
            `sweep`, a `SweepJobResult`; for an `activation_study`, an
            `ActivationResponse` (schemas below).
        started_at:
          type:
          - string
          - 'null'
          description: Start of the last attempt.
        status:
          $ref: '#/components/schemas/Status'
          description: State.
    JointsOut:
      type: object
      description: Joint spring-damper values.
      required:
      - k_c7
      - k_oc
      - b_c7
      - b_oc
      properties:
        b_c7:
          type: number
          format: double
          description: C7 damping, N·m·s/rad.
        b_oc:
          type: number
          format: double
          description: OC damping, N·m·s/rad.
        k_c7:
          type: number
          format: double
          description: C7 stiffness, N·m/rad.
        k_oc:
          type: number
          format: double
          description: OC stiffness, N·m/rad.
    JointsSpec:
      type: object
      description: |-
        Joint spring-dampers: explicit values, or a subject of paper Table II at
        an activation level.
      properties:
        activation:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Muscle activation in [0, 1] (0 relaxed, 1 tensed; default 0);
            interpolates every parameter linearly.
        b_c7:
          type:
          - number
          - 'null'
          format: double
          description: C7 damping, N·m·s/rad (≥ 0, at most 1e9).
        b_oc:
          type:
          - number
          - 'null'
          format: double
          description: OC damping, N·m·s/rad (≥ 0, at most 1e9).
        k_c7:
          type:
          - number
          - 'null'
          format: double
          description: 'C7 stiffness, N·m/rad (≥ 0, at most 1e9: Table II''s stiffest is 78).'
        k_oc:
          type:
          - number
          - 'null'
          format: double
          description: 'OC stiffness, N·m/rad (≥ 0, at most 1e9: Table II''s stiffest is 78).'
        subject:
          type:
          - integer
          - 'null'
          format: int64
          description: Subject 1–5 of paper Table II.
      additionalProperties: false
    KinematicsRequest:
      type: object
      description: Measured sagittal kinematics.
      required:
      - t
      properties:
        angular_acceleration:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: |-
            Head angular acceleration, rad/s² (for DAMAGE, the probability and
            its peak).
        angular_velocity:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: |-
            Head angular velocity, rad/s (for BrIC and its peak); each at most
            1e9 in magnitude, as the two below (beyond any head motion: a unit
            or file error).
        linear_acceleration:
          type:
          - array
          - 'null'
          items: {}
          description: |-
            Head-CoM linear acceleration, m/s²: `[[ax, ay], ...]` components or
            `[a, ...]` resultants (≥ 0), one form throughout (for HIC, the
            probability and its peak); a pair's resultant at most 1e9.
        t:
          type: array
          items:
            type: number
            format: double
          description: |-
            Sample times, s, strictly increasing. With an angular or linear
            acceleration, on average at most 15 ms apart (HIC15's window; head
            impacts are sampled at 10 kHz): coarser times, or times in
            milliseconds, are refused, as HIC and DAMAGE would read near 0 or
            wrong. With a linear acceleration, HIC judges every pair of samples
            within 36 ms of each other, at most 3 000 000 000 pairs (the worst
            record found took 1.2 s of one core in the slowest hour measured;
            no record costs more than the search before its block bound plus
            one test per 32 ends, and that search's worst took 18.4 s there,
            inside the 60 s request timeout): 1 000 000 samples fit at up to
            83 kHz; more
            pairs get a 422 on `/t`.
      additionalProperties: false
    LandmarkInfo:
      type: object
      description: A named head point.
      required:
      - name
      - point
      - description
      properties:
        description:
          type: string
          description: What it is.
        name:
          type: string
          description: Name.
        point:
          type: array
          items:
            type: number
            format: double
          description: Head-frame `[x, y]`, m.
    LimitsOut:
      type: object
      description: Limits in force on this server.
      required:
      - max_body_bytes
      - max_batch
      - max_grid_cells
      properties:
        max_batch:
          type: integer
          description: Most cases in one admittance batch.
          minimum: 0
        max_body_bytes:
          type: integer
          description: Largest request body, bytes.
          minimum: 0
        max_grid_cells:
          type: integer
          description: Most cells in a synchronous sweep.
          minimum: 0
    MeasuredSpec:
      type: object
      description: Measured response of one trial.
      required:
      - t
      - angular_velocity
      properties:
        angular_velocity:
          type: array
          items:
            type: number
            format: double
          description: Head angular velocity, rad/s (positive = extension).
        t:
          type: array
          items:
            type: number
            format: double
          description: Sample times, s, strictly increasing, ≥ 0, the last at most 10 s.
      additionalProperties: false
    MetricsOut:
      type: object
      description: Injury metrics (MODEL.md §7), each present when its inputs are.
      properties:
        bric:
          type:
          - number
          - 'null'
          format: double
          description: 'Sagittal BrIC: `|ω|max / 56.45 rad/s` (Takhounts et al. 2013).'
        concussion_probability:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Rowson & Duma (2013) combined concussion probability, 0–1, from the
            peak linear (g) and angular (rad/s²) accelerations. Its fitted
            cross term is negative (β₃ = −9.2·10⁻⁷ per g·rad/s²), so far beyond
            the football head impacts it was fitted to the value falls as a
            blow grows (1.5·10⁻⁹ at 2 000 g with 10⁵ rad/s²): read it within
            that range only.
        damage:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Sagittal DAMAGE (Gabler, Crandall & Panzer, Ann. Biomed. Eng.
            47:1971–1981, 2019; online 2018), from the angular acceleration.
        hic15:
          type:
          - number
          - 'null'
          format: double
          description: |-
            HIC15 (windows ≤ 15 ms; FMVSS 208 limit 700), from the resultant
            linear acceleration in g, exact over sample pairs. Absent when no
            two samples lie within 15 ms of each other (a simulation's
            `sample_rate` under 66.7 Hz): it cannot be computed from them.
        hic15_window:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: '`[t1, t2]` of the HIC15 window, s.'
        hic36:
          type:
          - number
          - 'null'
          format: double
          description: |-
            HIC36 (windows ≤ 36 ms; limit 1000); absent when no two samples
            lie within 36 ms (a `sample_rate` under 27.8 Hz).
        hic36_window:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: '`[t1, t2]` of the HIC36 window, s.'
        peak_angular_acceleration:
          oneOf:
          - $ref: '#/components/schemas/PeakOut'
            description: Largest |angular acceleration|, rad/s².
          - type: 'null'
        peak_angular_velocity:
          oneOf:
          - $ref: '#/components/schemas/PeakOut'
            description: Largest |angular velocity|, rad/s.
          - type: 'null'
        peak_linear_acceleration:
          oneOf:
          - $ref: '#/components/schemas/PeakOut'
            description: Largest resultant linear acceleration, m/s².
          - type: 'null'
        peak_linear_acceleration_g:
          type:
          - number
          - 'null'
          format: double
          description: The same in g (9.80665 m/s²).
    ModelChoices:
      type: object
      description: |-
        The model choices a fit or study was computed with (MODEL.md §3: the
        gravity and preload defaults are switchable, and the choice is stated
        in every response).
      required:
      - gravity
      - gravity_preload
      - torso
      - point
      - initial_deg
      properties:
        gravity:
          type: number
          format: double
          description: Gravity, m/s² (0 = off).
        gravity_preload:
          type: boolean
          description: Whether a constant preload `−G(q₀)` held the initial posture.
        initial_deg:
          type: array
          items:
            type: number
            format: double
          description: Posture at t = 0, `[c7_deg, oc_deg]`.
        point:
          type: array
          items:
            type: number
            format: double
          description: Point of application of every load, head frame `[x, y]`, m.
        torso:
          type: string
          description: 'Torso: `sliding` or `fixed`.'
    ModelPreset:
      type: object
      description: A built-in anatomy.
      required:
      - preset
      - head_mass
      - body_mass
      - neck_mass
      - lower_link_length
      - upper_link_length
      - head_inertia
      - neck_inertia
      - torso
      - gravity
      - source
      - landmarks
      properties:
        body_mass:
          type: number
          format: double
          description: Torso mass, kg.
        gravity:
          type: number
          format: double
          description: Gravity, m/s².
        head_inertia:
          type: number
          format: double
          description: Head inertia about its CoM, kg·m².
        head_mass:
          type: number
          format: double
          description: Head mass, kg.
        landmarks:
          type: array
          items:
            $ref: '#/components/schemas/LandmarkInfo'
          description: 'Named head points usable as `{"landmark": name}`.'
        lower_link_length:
          type: number
          format: double
          description: C7 → OC, m.
        neck_inertia:
          type: number
          format: double
          description: Neck inertia about its CoM, kg·m².
        neck_mass:
          type: number
          format: double
          description: Neck mass, kg.
        preset:
          type: string
          description: Preset name, usable as `model.preset`.
        source:
          type: string
          description: Source of the values.
        torso:
          $ref: '#/components/schemas/TorsoName'
          description: Torso mode.
        upper_link_length:
          type: number
          format: double
          description: OC → head CoM, m.
    ModelSpec:
      type: object
      description: |-
        The linkage model: a preset, with any field overriding its value.
        Default `{"preset": "human"}`.
      properties:
        body_mass:
          type:
          - number
          - 'null'
          format: double
          description: Torso mass `m_B`, kg (> 0, at most 1e9; unused with a fixed torso).
        gravity:
          type:
          - number
          - 'null'
          format: double
          description: Gravitational acceleration, m/s² (≥ 0, at most 1e9; 0 switches gravity off).
        head_inertia:
          type:
          - number
          - 'null'
          format: double
          description: Head moment of inertia about its CoM `H_zz`, kg·m² (> 0, at most 1e9).
        head_mass:
          type:
          - number
          - 'null'
          format: double
          description: Head mass `m_H`, kg (> 0, at most 1e9).
        lower_link_length:
          type:
          - number
          - 'null'
          format: double
          description: Lower link length `L` (C7 → OC), m (> 0, at most 1e9).
        neck_inertia:
          type:
          - number
          - 'null'
          format: double
          description: Neck moment of inertia about its CoM `N_zz`, kg·m² (≥ 0, at most 1e9).
        neck_mass:
          type:
          - number
          - 'null'
          format: double
          description: Neck mass `m_N`, kg (≥ 0, at most 1e9).
        preset:
          oneOf:
          - $ref: '#/components/schemas/PresetName'
            description: Preset to start from (default `human`).
          - type: 'null'
        torso:
          oneOf:
          - $ref: '#/components/schemas/TorsoName'
            description: 'Torso mode (preset''s default: human sliding, woodpecker fixed).'
          - type: 'null'
        upper_link_length:
          type:
          - number
          - 'null'
          format: double
          description: Upper link length `h` (OC → head CoM), m (> 0, at most 1e9).
      additionalProperties: false
    NominalPosture:
      type: object
      description: A documented nominal posture.
      required:
      - preset
      - c7_deg
      - oc_deg
      - derivation
      properties:
        c7_deg:
          type: number
          format: double
          description: C7 angle, degrees.
        derivation:
          type: string
          description: How it was derived.
        oc_deg:
          type: number
          format: double
          description: OC angle, degrees.
        preset:
          type: string
          description: Model preset.
    OtherMinimumOut:
      type: object
      description: A local minimum other than the fit's optimum.
      required:
      - joints
      - cost
      properties:
        cost:
          type: number
          format: double
          description: Its `Σ (ω_sim − ω_exp)²` over all trials, (rad/s)².
        joints:
          $ref: '#/components/schemas/JointsOut'
          description: Its joint parameters.
    ParameterOut:
      type: object
      description: One parameter of a fit result.
      required:
      - name
      - value
      - interval
      - determined
      - widened
      properties:
        determined:
          type: boolean
          description: |-
            Whether the data determine it: the interval is narrower than the
            value's magnitude (±50 % when symmetric). A value at 0 never is;
            read its interval.
        interval:
          type: array
          items:
            type: number
            format: double
          description: |-
            Approximate 95 % interval `[lo, hi]`, clipped to the bounds: the
            values at which the cost, minimised over the other three
            parameters, has risen by `χ²₁(0.95) σ² N/N_eff` (`σ²` the residual
            variance, `N/N_eff` the variance inflation of autocorrelated
            residuals, from their lag-1 autocorrelation). A profile follows the
            valley along which stiffness and damping trade off, so the interval
            may be asymmetric. On synthetic laboratory data at 40 dB, 79 of 80
            such intervals held the truth, and their width matched the
            estimates' spread to 0.93–1.29× before any was widened (below;
            widened ones, the hull of two regions, are wider). No interval is
            narrower than the
            largest shift of the optimum the integrator's own error could
            cause (`integration_error_rms`; see `intervals`). The profile is
            searched outwards from the optimum and can miss a second dip: where
            a local start found a point whose cost is within that rise of the
            optimum's, the interval is widened to hold it, and about another
            minimum so found (`other_minima`) its own region's ends are
            searched the same way (where `intervals` is `profile`) and held too
            (`widened`). A widened interval
            is the hull of both regions: values between them may fit worse.
            It depends on the local starts (`options.local_starts`; none with
            0).
        name:
          type: string
          description: '`k_c7`, `k_oc`, `b_c7` or `b_oc`.'
        value:
          type: number
          format: double
          description: Best value (N·m/rad or N·m·s/rad).
        widened:
          type: boolean
          description: |-
            Whether `interval` was widened beyond the profile's ends: to hold a
            point a local start reached within the cost rise (not necessarily
            one listed in `other_minima`) or, where `intervals` is `profile`,
            the region about a listed minimum within it (see `interval`).
    PeakOut:
      type: object
      description: 'A peak: the largest magnitude and when.'
      required:
      - value
      - time
      properties:
        time:
          type: number
          format: double
          description: Time, s.
        value:
          type: number
          format: double
          description: Signed value at the peak (magnitude for linear acceleration).
    PeaksOut:
      type: object
      description: Peaks of the response.
      required:
      - c7_deg
      - oc_deg
      properties:
        angular_acceleration:
          oneOf:
          - $ref: '#/components/schemas/PeakOut'
            description: Largest |angular acceleration|, rad/s².
          - type: 'null'
        angular_velocity:
          oneOf:
          - $ref: '#/components/schemas/PeakOut'
            description: Largest |angular velocity|, rad/s.
          - type: 'null'
        c7_deg:
          $ref: '#/components/schemas/PeakOut'
          description: |-
            The C7 angle farthest from its initial value, degrees (signed:
            the angle itself), and its time. The linkage has no joint limits
            or end stops (linear springs): a severe load carries
            the angles past any physiological range, where the motion is no
            longer a neck's, so read this before the metrics.
        linear_acceleration:
          oneOf:
          - $ref: '#/components/schemas/PeakOut'
            description: Largest resultant linear acceleration, m/s².
          - type: 'null'
        oc_deg:
          $ref: '#/components/schemas/PeakOut'
          description: |-
            The OC angle farthest from its initial value, degrees, and its
            time (as `c7_deg`).
    PlaneSpec:
      type: object
      description: Plane contact.
      required:
      - normal
      properties:
        normal:
          type: array
          items:
            type: number
            format: double
          description: |-
            Unit normal `[nx, ny]` (normalised by the service), world frame,
            pointing from the plane toward the head. `[-1, 0]`: a vertical
            plane in front of the face. The contact is sought on the profile
            only: `human_face` runs vertex → forehead → chin, so a plane behind
            the head (`nx > 0`) meets its vertex point, not the occiput, which
            no built-in profile holds (give a `profile` that does).
      additionalProperties: false
    PointSpec:
      type: object
      description: |-
        A point fixed on the head, in exactly one of three forms: head-frame
        `{x, y}` (m, origin at the head CoM, `y` along OC → CoM, `x`
        anterior), the paper's polar `{rho, gamma_deg}` (eq. 9:
        `(x, y) = ρ(−sin γ, cos γ)`), or `{landmark}` (a named point of the
        model's preset, listed by `GET /v1/presets`).
      properties:
        gamma_deg:
          type:
          - number
          - 'null'
          format: double
          description: 'Polar angle, degrees in [-180, 180]: `γ = atan2(−x, y)`.'
        landmark:
          type:
          - string
          - 'null'
          description: Name of a landmark, e.g. `com`.
        rho:
          type:
          - number
          - 'null'
          format: double
          description: Polar radius from the head CoM, m, in [0, 10].
        x:
          type:
          - number
          - 'null'
          format: double
          description: Head-frame anterior coordinate, m, within ±10.
        y:
          type:
          - number
          - 'null'
          format: double
          description: Head-frame superior coordinate (along OC → CoM), m, within ±10.
      additionalProperties: false
    PresetName:
      type: string
      description: Name of a built-in anatomy.
      enum:
      - human
      - woodpecker
    PresetsResponse:
      type: object
      description: Response of `GET /v1/presets`.
      required:
      - models
      - profiles
      - nominal_postures
      - subjects
      - defaults
      - limits
      properties:
        defaults:
          $ref: '#/components/schemas/Defaults'
          description: Defaults.
        limits:
          $ref: '#/components/schemas/LimitsOut'
          description: Limits.
        models:
          type: array
          items:
            $ref: '#/components/schemas/ModelPreset'
          description: Built-in anatomies.
        nominal_postures:
          type: array
          items:
            $ref: '#/components/schemas/NominalPosture'
          description: Nominal postures.
        profiles:
          type: array
          items:
            $ref: '#/components/schemas/ProfileInfo'
          description: Built-in head profiles.
        subjects:
          type: array
          items:
            $ref: '#/components/schemas/SubjectInfo'
          description: Paper Table II.
    Problem:
      type: object
      description: RFC 9457 problem details.
      required:
      - type
      - title
      - status
      - detail
      properties:
        detail:
          type: string
          description: What went wrong with this request.
        errors:
          type: array
          items:
            $ref: '#/components/schemas/FieldError'
          description: Offending fields, for validation failures.
        status:
          type: integer
          format: int32
          description: HTTP status code.
          minimum: 0
        title:
          type: string
          description: Short summary of the kind of problem.
        type:
          type: string
          description: URI reference naming the kind of problem, `urn:headneck:problem:<kind>`.
    ProfileInfo:
      type: object
      description: A built-in head profile.
      required:
      - name
      - preset
      - vertices
      - source
      properties:
        name:
          type: string
          description: Name, usable as `profile`.
        preset:
          type: string
          description: The preset whose default profile this is.
        source:
          type: string
          description: Source of the geometry.
        vertices:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: Vertices `[x, y]`, head frame, m.
    ProfilePointOut:
      type: object
      description: Admittance at one point of the profile.
      required:
      - head
      - world
      - arc_length
      - fra
      - fla
      properties:
        arc_length:
          type: number
          format: double
          description: Arc length along the profile from its first vertex, m.
        fla:
          type: number
          format: double
          description: FLA, m/s² per N.
        fra:
          type: number
          format: double
          description: FRA, rad/s² per N (signed; positive tips the head backward).
        head:
          type: array
          items:
            type: number
            format: double
          description: Head-frame position, m.
        ratio:
          type:
          - number
          - 'null'
          format: double
          description: '`|fra|/fla`, rad/m (`null` where FLA = 0).'
        world:
          type: array
          items:
            type: number
            format: double
          description: World position, m (C7 at the origin).
    ProfileRequest:
      type: object
      description: Request of `POST /v1/profile-admittance`.
      required:
      - configuration
      properties:
        configuration:
          $ref: '#/components/schemas/ConfigurationSpec'
          description: Posture.
        direction:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: |-
            Force direction `[ux, uy]`, world frame (normalised); default
            `[-1, 0]`.
        model:
          oneOf:
          - $ref: '#/components/schemas/ModelSpec'
            description: 'The model (default `{"preset": "human"}`).'
          - type: 'null'
        profile:
          oneOf:
          - $ref: '#/components/schemas/ProfileSpec'
            description: 'Profile (default: the preset''s built-in one).'
          - type: 'null'
        samples:
          type:
          - integer
          - 'null'
          format: int64
          description: |-
            Evaluate at this many points equally spaced along the arc length,
            ends included (1 to 100 000; 1 is the midpoint); default: at the
            profile's vertices.
      additionalProperties: false
    ProfileResponse:
      type: object
      description: Response of `POST /v1/profile-admittance`.
      required:
      - points
      - min_abs_fra
      - max_abs_fra
      - profile
      - direction
      properties:
        direction:
          type: array
          items:
            type: number
            format: double
          description: Unit force direction used, world frame.
        max_abs_fra:
          type: integer
          description: Index into `points` of the maximum |FRA|.
          minimum: 0
        min_abs_fra:
          type: integer
          description: |-
            Index into `points` of the minimum |FRA| (the optimal contact
            point of paper Fig. 4a).
          minimum: 0
        points:
          type: array
          items:
            $ref: '#/components/schemas/ProfilePointOut'
          description: Points in profile order.
        profile:
          type: string
          description: 'Profile used: built-in name or `custom`.'
    ProfileSpec:
      oneOf:
      - type: string
        description: A built-in profile's name.
      - type: array
        items:
          type: array
          items:
            type: number
            format: double
        description: Vertices `[x, y]`, head frame, m, each coordinate within ±10.
      description: |-
        A head profile: the name of a built-in one (`human_face`,
        `woodpecker_beak`) or a polyline `[[x, y], ...]` in the head frame, m
        (at least 2 vertices, at most 10 000, not all coincident, each
        coordinate within ±10 m). A helmet
        shell or facemask outline goes here.
    RangeSpec:
      type: object
      description: An inclusive grid of angles.
      required:
      - from
      - to
      - steps
      properties:
        from:
          type: number
          format: double
          description: First angle, degrees in [-180, 180].
        steps:
          type: integer
          format: int64
          description: |-
            Number of grid points, ends included, ≥ 1. One is the single angle
            `from = to` (a `to` elsewhere, which one point cannot include, is a
            422); more than 1 needs `to` ≠ `from`, the points at least 1e-9°
            apart. At most 1 000 000 on one axis, and the grid within the cell
            limits.
        to:
          type: number
          format: double
          description: |-
            Last angle, degrees in [-180, 180]; may be below `from` (the axis
            then descends).
      additionalProperties: false
    SimulationRequest:
      type: object
      description: Request of `POST /v1/simulations`.
      required:
      - joints
      - force
      - duration
      properties:
        direction:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: |-
            Force direction `[ux, uy]`, world frame (half_sine, impulse;
            normalised; default `[-1, 0]`).
        duration:
          type: number
          format: double
          description: Simulated time, s (> 0).
        force:
          $ref: '#/components/schemas/ForceSpec'
          description: The load.
        gravity_preload:
          type:
          - boolean
          - 'null'
          description: |-
            Hold the initial posture against gravity with a constant preload
            `−G(q₀)` (default true; false lets gravity act from t = 0).
        initial:
          oneOf:
          - $ref: '#/components/schemas/ConfigurationSpec'
            description: Posture at t = 0, at rest (default upright).
          - type: 'null'
        joints:
          $ref: '#/components/schemas/JointsSpec'
          description: 'Joint spring-dampers (required): explicit or `{subject, activation}`.'
        model:
          oneOf:
          - $ref: '#/components/schemas/ModelSpec'
            description: |-
              The model (default `{"preset": "human"}`); `gravity: 0` switches
              gravity off.
          - type: 'null'
        point:
          oneOf:
          - $ref: '#/components/schemas/PointSpec'
            description: Point of application (default the head CoM).
          - type: 'null'
        rest:
          oneOf:
          - $ref: '#/components/schemas/ConfigurationSpec'
            description: 'Spring rest angles (default: the initial posture).'
          - type: 'null'
        sample_rate:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Output samples per second, Hz (default 10 000): samples at
            `i / sample_rate`, `i = 0 … round(duration · sample_rate)`. Peaks
            and metrics are read from these samples, so a coarse rate misses
            a short blow's peaks (at 100 Hz, a 10 ms pulse's HIC15 reads about
            1/100 of its value): keep 10 kHz, NHTSA's rate for head
            accelerations, when they matter. With metrics (JSON), HIC judges
            every pair of samples within 36 ms of each other, at most
            3 000 000 000 pairs (the worst record found took 1.2 s of one core
            in the slowest hour measured; no record costs more than the search
            before its block bound plus one test per 32 ends, and that search's
            worst took 18.4 s there, inside the 60 s request timeout): beyond,
            a 422 on
            `/sample_rate` (1 000 000 samples fit at up to 83 kHz; 1 MHz fits
            0.1 s).
        tolerances:
          oneOf:
          - $ref: '#/components/schemas/TolerancesSpec'
            description: Integrator tolerances.
          - type: 'null'
      additionalProperties: false
    SimulationResponse:
      type: object
      description: Response of `POST /v1/simulations` (JSON).
      required:
      - t
      - c7_deg
      - oc_deg
      - torso_x
      - angular_velocity
      - angular_acceleration
      - linear_acceleration
      - force
      - peaks
      - metrics
      - settings
      properties:
        angular_acceleration:
          type: array
          items:
            type: number
            format: double
          description: Head angular acceleration, rad/s².
        angular_velocity:
          type: array
          items:
            type: number
            format: double
          description: Head angular velocity `θ̇ + φ̇`, rad/s (positive = extension).
        c7_deg:
          type: array
          items:
            type: number
            format: double
          description: C7 angle, degrees.
        force:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: Applied force `[fx, fy]`, world frame, N.
        linear_acceleration:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: |-
            Head-CoM kinematic acceleration `[ax, ay]`, world frame, m/s²,
            gravity not included. An accelerometer at the CoM, upright, reads
            this plus `[0, g]` (expressed in its own axes).
        metrics:
          $ref: '#/components/schemas/MetricsOut'
          description: Injury metrics.
        oc_deg:
          type: array
          items:
            type: number
            format: double
          description: OC angle, degrees.
        peaks:
          $ref: '#/components/schemas/PeaksOut'
          description: |-
            Peaks: the kinematic ones (as in `metrics`) and the joints'
            largest excursions.
        settings:
          $ref: '#/components/schemas/SimulationSettings'
          description: Resolved settings.
        t:
          type: array
          items:
            type: number
            format: double
          description: Sample times, s.
        torso_x:
          type: array
          items:
            type: number
            format: double
          description: Torso position, m (0 with a fixed torso).
    SimulationSettings:
      type: object
      description: What the service resolved for a simulation.
      required:
      - gravity
      - gravity_preload
      - preload_torque
      - rest_deg
      - torso
      - joints
      - point
      - integrator
      - rtol
      - atol
      - steps
      - evaluations
      - samples
      - sample_rate
      - linear_acceleration
      properties:
        atol:
          type: number
          format: double
          description: Absolute tolerance.
        evaluations:
          type: integer
          description: Right-hand-side evaluations.
          minimum: 0
        gravity:
          type: number
          format: double
          description: Gravity used, m/s² (0 = off).
        gravity_preload:
          type: boolean
          description: Whether the preload `−G(q₀)` held the initial posture.
        integrator:
          type: string
          description: Integrator.
        joints:
          type: array
          items:
            type: number
            format: double
          description: 'Joint values used: `[k_c7, k_oc, b_c7, b_oc]`, N·m/rad and N·m·s/rad.'
        linear_acceleration:
          type: string
          description: What `linear_acceleration` is.
        point:
          type: array
          items:
            type: number
            format: double
          description: Point of application, head frame, m.
        preload_torque:
          type: array
          items:
            type: number
            format: double
          description: The preload's generalized torques at C7 and OC, N·m.
        rest_deg:
          type: array
          items:
            type: number
            format: double
          description: Spring rest angles `[c7, oc]`, degrees.
        rtol:
          type: number
          format: double
          description: Relative tolerance.
        sample_rate:
          type: number
          format: double
          description: Sample rate, Hz.
        samples:
          type: integer
          description: Output samples.
          minimum: 0
        steps:
          type: integer
          description: Integrator steps taken.
          minimum: 0
        torso:
          type: string
          description: Torso mode.
    Status:
      type: string
      description: Job states.
      enum:
      - queued
      - running
      - succeeded
      - failed
      - cancelled
    SubjectEntry:
      oneOf:
      - type: integer
        format: int64
        description: A subject of paper Table II, 1 to 5, relaxed and tensed as fitted.
      - $ref: '#/components/schemas/SubjectPairSpec'
        description: A pair of joints to interpolate between.
      description: |-
        One entry of a study's `subjects`: a subject of paper Table II, or a
        pair of joints.
    SubjectInfo:
      type: object
      description: A subject of paper Table II.
      required:
      - subject
      - relaxed
      - relaxed_vaf
      - tensed
      - tensed_vaf
      properties:
        relaxed:
          $ref: '#/components/schemas/JointsOut'
          description: Relaxed (activation 0) fit.
        relaxed_vaf:
          type: number
          format: double
          description: VAF of the relaxed fit, %.
        subject:
          type: integer
          format: int32
          description: Subject number, usable as `joints.subject`.
          minimum: 0
        tensed:
          $ref: '#/components/schemas/JointsOut'
          description: Tensed (activation 1) fit.
        tensed_vaf:
          type: number
          format: double
          description: VAF of the tensed fit, %.
    SubjectPairSpec:
      type: object
      description: The two ends of a study's activation levels for one subject.
      required:
      - relaxed
      - tensed
      properties:
        relaxed:
          $ref: '#/components/schemas/JointsSpec'
          description: The joints at activation level 0.
        tensed:
          $ref: '#/components/schemas/JointsSpec'
          description: The joints at activation level 1.
      additionalProperties: false
    SweepJobResult:
      type: object
      description: 'Result of a sweep job: the grids are files (`GET /v1/jobs/{id}/result/fra.npy`, …).'
      required:
      - shape
      - c7_deg
      - oc_deg
      - summary
      - settings
      - files
      properties:
        c7_deg:
          type: array
          items:
            type: number
            format: double
          description: Row angles (C7), degrees.
        files:
          type: object
          description: |-
            URLs of the grids as NumPy `.npy` (`<f8`, C order): `fra`, `fla`,
            `ratio` of shape `[c7 steps, oc steps]`, and in plane mode `contact`,
            each cell's contact point `[x, y]` (head frame, m), shape `[c7
            steps, oc steps, 2]`.
          additionalProperties:
            type: string
          propertyNames:
            type: string
        oc_deg:
          type: array
          items:
            type: number
            format: double
          description: Column angles (OC), degrees.
        settings:
          $ref: '#/components/schemas/SweepSettings'
          description: Resolved settings.
        shape:
          type: array
          items:
            type: integer
            minimum: 0
          description: '`[c7 steps, oc steps]`.'
        summary:
          $ref: '#/components/schemas/SweepSummaryOut'
          description: Extremes.
    SweepRequest:
      type: object
      description: Request of `POST /v1/sweeps`.
      required:
      - c7_deg
      - oc_deg
      - contact
      properties:
        c7_deg:
          $ref: '#/components/schemas/RangeSpec'
          description: 'Rows: C7 angles.'
        contact:
          $ref: '#/components/schemas/ContactSpec'
          description: Point or plane contact.
        direction:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: |-
            Force direction `[ux, uy]`, world frame (normalised). Default: the
            plane normal in plane mode, `[-1, 0]` in point mode.
        model:
          oneOf:
          - $ref: '#/components/schemas/ModelSpec'
            description: 'The model (default `{"preset": "human"}`).'
          - type: 'null'
        oc_deg:
          $ref: '#/components/schemas/RangeSpec'
          description: 'Columns: OC angles.'
      additionalProperties: false
    SweepResponse:
      type: object
      description: Response of `POST /v1/sweeps` (JSON).
      required:
      - c7_deg
      - oc_deg
      - fra
      - fla
      - ratio
      - summary
      - settings
      properties:
        c7_deg:
          type: array
          items:
            type: number
            format: double
          description: Row angles (C7), degrees.
        contact:
          type:
          - array
          - 'null'
          items:
            type: array
            items:
              type: array
              items:
                type: number
                format: double
          description: |-
            Plane mode: contact point of each cell, head frame `[x, y]`, m,
            `[c7][oc]`.
        fla:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: FLA, m/s² per N, `[c7][oc]`.
        fra:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: FRA, rad/s² per N, `[c7][oc]`.
        oc_deg:
          type: array
          items:
            type: number
            format: double
          description: Column angles (OC), degrees.
        ratio:
          type: array
          items:
            type: array
            items:
              type:
              - number
              - 'null'
              format: double
          description: '`|FRA|/FLA`, rad/m, `[c7][oc]`; `null` where FLA = 0.'
        settings:
          $ref: '#/components/schemas/SweepSettings'
          description: Resolved settings.
        summary:
          $ref: '#/components/schemas/SweepSummaryOut'
          description: Extremes.
    SweepSettings:
      type: object
      description: What the service resolved.
      required:
      - contact
      - direction
      - preset
      properties:
        contact:
          type: string
          description: '`point` or `plane`.'
        direction:
          type: array
          items:
            type: number
            format: double
          description: Unit force direction, world frame.
        normal:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: 'Plane mode: unit normal.'
        point:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: 'Point mode: the point, head frame, m.'
        preset:
          type: string
          description: Model preset the parameters started from.
        profile:
          type:
          - string
          - 'null'
          description: 'Plane mode: built-in profile name, or `custom`.'
    SweepSummaryOut:
      type: object
      description: Extremes of the grid.
      required:
      - min_abs_fra
      - max_abs_fra
      properties:
        fra_span:
          type:
          - number
          - 'null'
          format: double
          description: '`max |FRA| / min |FRA|` over the grid (`null` when min is 0).'
        max_abs_fra:
          $ref: '#/components/schemas/CellValue'
          description: Cell of maximum |FRA|.
        max_ratio:
          oneOf:
          - $ref: '#/components/schemas/CellValue'
            description: Cell of maximum ratio (`null` if FLA is 0 everywhere).
          - type: 'null'
        min_abs_fra:
          $ref: '#/components/schemas/CellValue'
          description: Cell of minimum |FRA|.
    TolerancesSpec:
      type: object
      description: Integrator tolerances (optional).
      properties:
        atol:
          type:
          - number
          - 'null'
          format: double
          description: Absolute tolerance per step, in [1e-15, 1e-3] (default 1e-11).
        rtol:
          type:
          - number
          - 'null'
          format: double
          description: Relative tolerance per step, in [1e-13, 1e-3] (default 1e-9).
      additionalProperties: false
    TorsoName:
      type: string
      description: Torso mode.
      enum:
      - sliding
      - fixed
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: Required on /v1/* only when the service runs with --api-token or --api-token-file (HEADNECK_API_TOKEN); /metrics too with --metrics-require-token.
tags:
- name: system
  description: Health, readiness, metrics, this document
- name: model
  description: Presets and admittances of the linkage model
- name: simulation
  description: Impact simulation and injury metrics (paper Figs. 2, 4b, 5c–e)
- name: jobs
  description: 'Background jobs: subject-specific fits (paper §II.C), large sweeps and large activation studies'
- name: studies
  description: Posture sweeps and profile scans (paper Figs. 3, 4a, 6)
