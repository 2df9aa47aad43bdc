# Stand-in for the official `rust:1-slim-bookworm` image, for machines that
# cannot reach Docker Hub (the development machine reaches Debian's archive
# and static.rust-lang.org only). Built by tools/reliability/container.py
# from a Debian bookworm base it imported from debootstrap; laid out like
# the official image (rustup and cargo under /usr/local, minimal profile,
# gcc and the C library headers for crates that build C). `extra-ca/` holds
# the host's own extra certificate authorities (its /usr/local/share/
# ca-certificates), so that a network that re-signs TLS, as this machine's
# egress proxy does, is trusted inside the build as it is on the host.
ARG BASE=headneck-standin/debian:bookworm-slim
FROM ${BASE}
ARG RUST_VERSION=stable
ENV RUSTUP_HOME=/usr/local/rustup \
    CARGO_HOME=/usr/local/cargo \
    PATH=/usr/local/cargo/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        ca-certificates curl gcc libc6-dev \
    && rm -rf /var/lib/apt/lists/*
COPY extra-ca/ /usr/local/share/ca-certificates/
RUN update-ca-certificates \
    && curl --proto '=https' --tlsv1.2 -sSf -o /tmp/rustup-init \
        https://static.rust-lang.org/rustup/dist/x86_64-unknown-linux-gnu/rustup-init \
    && chmod +x /tmp/rustup-init \
    && /tmp/rustup-init -y --no-modify-path --profile minimal --default-toolchain "$RUST_VERSION" \
    && rm /tmp/rustup-init \
    && chmod -R a+w "$RUSTUP_HOME" "$CARGO_HOME" \
    && rustc --version && cargo --version
