"""Checks docker/compose.yaml without a Docker engine: the keys are Compose's, every volume and
dependency named is declared, and the token bootstrap writes to the database the server serves
from, on the volume the Dockerfile declares. The `scaled` profile's instances must serve one
PostgreSQL database of a service of the profile, join one NATS service's cluster, and wait for
a bootstrap that writes its token to that database. Exits 1 naming each problem."""

import re
import shlex
import sys
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
TOP_LEVEL = {"name", "services", "volumes", "networks", "configs", "secrets", "include", "version"}
SERVICE_KEYS = {
    "build", "image", "command", "entrypoint", "environment", "env_file", "ports", "volumes",
    "depends_on", "restart", "healthcheck", "user", "working_dir", "networks", "profiles",
    "read_only", "security_opt", "cap_drop", "cap_add", "tmpfs", "logging", "init", "expose",
}
CONDITIONS = {"service_started", "service_healthy", "service_completed_successfully"}
RESTART = {"no", "always", "on-failure", "unless-stopped"}


def words(value):
    """A command as a list of words, whether Compose was given a list or a string."""
    if isinstance(value, list):
        return [w for item in value for w in shlex.split(str(item))]
    return shlex.split(str(value or ""))


def option(argv, name):
    """The value after `name` in argv, or None."""
    for i, word in enumerate(argv[:-1]):
        if word == name:
            return argv[i + 1]
    return None


def check(compose, dockerfile):
    problems = []
    unknown = set(compose) - TOP_LEVEL
    if unknown:
        problems.append(f"unknown top-level keys {sorted(unknown)}")
    services = compose.get("services") or {}
    volumes = compose.get("volumes") or {}
    declared = re.search(r'^VOLUME\s+\["([^"]+)"\]', dockerfile, re.M)
    volume_dir = declared.group(1) if declared else None
    if volume_dir is None:
        problems.append("the Dockerfile declares no VOLUME")
    for name, service in services.items():
        extra = set(service) - SERVICE_KEYS
        if extra:
            problems.append(f"{name}: unknown keys {sorted(extra)}")
        if "image" not in service and "build" not in service:
            problems.append(f"{name}: neither image nor build")
        if str(service.get("restart", "no")) not in RESTART:
            problems.append(f"{name}: restart {service['restart']!r} is not one of {sorted(RESTART)}")
        ours = "build" in service or str(service.get("image", "")).startswith("tagsight:")
        for mount in service.get("volumes", []):
            source, _, target = str(mount).partition(":")
            if not source.startswith((".", "/")) and source not in volumes:
                problems.append(f"{name}: volume {source!r} is not declared")
            if ours and volume_dir and target.split(":")[0] != volume_dir:
                problems.append(f"{name}: mounts {target!r}, the Dockerfile's volume is {volume_dir}")
        depends = service.get("depends_on", {})
        for other, spec in (depends.items() if isinstance(depends, dict) else [(d, {}) for d in depends]):
            if other not in services:
                problems.append(f"{name}: depends on unknown service {other!r}")
            if spec.get("condition", "service_started") not in CONDITIONS:
                problems.append(f"{name}: unknown condition {spec.get('condition')!r}")
    server = services.get("tagsight")
    bootstrap = services.get("bootstrap")
    if server is None or bootstrap is None:
        return problems + ["services tagsight and bootstrap are both needed"]
    serve = words(server.get("command"))
    token = words(bootstrap.get("command"))
    if serve[:1] != ["serve"]:
        problems.append("tagsight: the command must be `serve ...`")
    at = next((i for i in range(len(token) - 2) if token[i:i + 3] == ["tagsight", "token", "create"]), None)
    if at is None:
        problems.append("bootstrap: runs no `tagsight token create`")
    else:
        create = token[at:]
        for flag in ("--database", "--role", "--name"):
            if option(create, flag) is None:
                problems.append(f"bootstrap: `token create` lacks {flag}")
        if option(create, "--role") not in ("admin", "installer", "device", "viewer", None):
            problems.append("bootstrap: unknown role")
        if option(create, "--database") != option(serve, "--database"):
            problems.append("bootstrap writes its token to another database than tagsight serves")
        database = option(serve, "--database") or ""
        if volume_dir and not database.startswith(volume_dir + "/"):
            problems.append(f"tagsight: the database {database!r} is not on the volume {volume_dir}")
    condition = (server.get("depends_on") or {}).get("bootstrap", {}).get("condition")
    if condition != "service_completed_successfully":
        problems.append("tagsight must wait for the bootstrap to complete successfully")
    return problems + check_scaled(services)


def host_of(url):
    """The host of a scheme://[user[:password]@]host[:port][/path] URL."""
    rest = url.split("://", 1)[-1].split("/", 1)[0]
    return rest.rsplit("@", 1)[-1].rsplit(":", 1)[0]


def check_scaled(services):
    """The `scaled` profile: at least two instances on one PostgreSQL database and one NATS."""
    problems = []
    scaled = {name: s for name, s in services.items() if "scaled" in (s.get("profiles") or [])}
    if not scaled:
        return ["no service has the `scaled` profile"]
    instances = {n: words(s.get("command")) for n, s in scaled.items() if words(s.get("command"))[:1] == ["serve"]}
    if len(instances) < 2:
        problems.append(f"scaled: {len(instances)} tagsight instances, at least 2 are needed")
    databases = {option(argv, "--database") for argv in instances.values()}
    natses = {option(argv, "--nats-url") for argv in instances.values()}
    if len(databases) != 1 or not str(next(iter(databases))).startswith("postgres://"):
        problems.append(f"scaled: the instances must share one postgres:// database, not {sorted(map(str, databases))}")
    if len(natses) != 1 or not str(next(iter(natses))).startswith("nats://"):
        problems.append(f"scaled: the instances must share one nats:// URL, not {sorted(map(str, natses))}")
    database = next(iter(databases)) if len(databases) == 1 else None
    nats = next(iter(natses)) if len(natses) == 1 else None
    for role, url in (("database", database), ("NATS", nats)):
        if url and host_of(url) not in scaled:
            problems.append(f"scaled: the {role} host {host_of(url)!r} is not a service of the profile")
    if nats and "-js" not in words(scaled.get(host_of(nats), {}).get("command")):
        problems.append("scaled: the NATS service must run with JetStream (-js)")
    bootstraps = [n for n, s in scaled.items() if "token create" in " ".join(words(s.get("command")))]
    if not bootstraps:
        problems.append("scaled: no service creates the admin token")
    for bootstrap in bootstraps:
        token = words(scaled[bootstrap].get("command"))
        at = next((i for i in range(len(token) - 2) if token[i:i + 3] == ["tagsight", "token", "create"]), None)
        if at is not None and database and option(token[at:], "--database") != database:
            problems.append(f"scaled: {bootstrap} writes its token to another database than the instances serve")
    for name, argv in instances.items():
        depends = scaled[name].get("depends_on") or {}
        if not any(depends.get(b, {}).get("condition") == "service_completed_successfully" for b in bootstraps):
            problems.append(f"scaled: {name} must wait for the token bootstrap to complete successfully")
        if nats and host_of(nats) not in depends:
            problems.append(f"scaled: {name} must depend on the NATS service")
    ports = [str(p).split(":")[0] for s in scaled.values() for p in s.get("ports", [])]
    if len(ports) != len(set(ports)):
        problems.append(f"scaled: host ports published twice: {ports}")
    return problems


def main():
    compose = yaml.safe_load((HERE / "compose.yaml").read_text())
    dockerfile = (HERE / "Dockerfile").read_text()
    problems = check(compose, dockerfile)
    for problem in problems:
        print(f"docker/compose.yaml: {problem}", file=sys.stderr)
    if not problems:
        print("docker/compose.yaml: ok")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
