"""A ``tls://`` Dask scheduler on loopback with a throwaway certificate authority made here."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from bench_helpers import make_dataset
from lostmetric.benchmark.execution import connect
from lostmetric.cli import main
from lostmetric.errors import InputError, InputWarning

distributed = pytest.importorskip("distributed")
if shutil.which("openssl") is None:
    pytest.skip("needs the openssl command to make test certificates", allow_module_level=True)

TESTS = str(Path(__file__).resolve().parent)


def _openssl(*args: str, cwd: Path) -> None:
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


def _authority(folder: Path, name: str) -> tuple[Path, Path, Path]:
    """A CA and a certificate for 127.0.0.1 signed by it: (ca.pem, cert.pem, key.pem)."""
    folder.mkdir()
    _openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out",
             "ca.pem", "-days", "1", "-subj", f"/CN={name}-ca", cwd=folder)  # fmt: skip
    (folder / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    _openssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "key.pem", "-out", "node.csr",
             "-subj", "/CN=localhost", cwd=folder)  # fmt: skip
    _openssl("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
             "-CAcreateserial", "-out", "cert.pem", "-days", "1", "-extfile", "ext.cnf",
             cwd=folder)  # fmt: skip
    return folder / "ca.pem", folder / "cert.pem", folder / "key.pem"


@pytest.fixture(scope="module")
def pki(tmp_path_factory):
    root = tmp_path_factory.mktemp("pki")
    return {"good": _authority(root / "good", "good"), "other": _authority(root / "other", "x")}


@pytest.fixture(scope="module")
def cluster(pki):
    from distributed.security import Security

    ca, cert, key = (str(p) for p in pki["good"])
    security = Security(
        tls_ca_file=ca,
        tls_scheduler_cert=cert,
        tls_scheduler_key=key,
        tls_worker_cert=cert,
        tls_worker_key=key,
        tls_client_cert=cert,
        tls_client_key=key,
        require_encryption=True,
    )
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tls://",
        host="127.0.0.1",
        security=security,
        dashboard_address=None,
        silence_logs=40,
    ) as c:
        yield c


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("tls") / "ds")


BENCH = ["--n-grid", "2,4", "--seeds", "1", "--no-refine", "--modules", "kmeans",
         "--signatures", "hue", "--no-report", "--no-progress"]  # fmt: skip


def _tls(pki_entry) -> list[str]:
    ca, cert, key = pki_entry
    return ["--tls-ca-file", str(ca), "--tls-cert", str(cert), "--tls-key", str(key)]


def test_bench_over_tls_equals_local(cluster, pki, data, tmp_path, capsys):
    local, remote = tmp_path / "local", tmp_path / "tls"
    argv = ["bench", str(data), *BENCH]
    assert main([*argv, "--jobs", "1", "--store", str(tmp_path / "a.db"), "--out", str(local)]) == 0
    code = main(
        [*argv, "--scheduler", cluster.scheduler_address, *_tls(pki["good"])]
        + ["--store", str(tmp_path / "b.db"), "--out", str(remote)]
    )
    assert code == 0, capsys.readouterr().err
    assert "2 configurations computed" in capsys.readouterr().out
    assert (local / "table2.csv").read_text() == (remote / "table2.csv").read_text()
    assert (local / "curves.csv").read_text() == (remote / "curves.csv").read_text()


def test_tls_settings_from_dask_config(cluster, pki):
    import dask

    ca, cert, key = (str(p) for p in pki["good"])
    tls = {
        "distributed.comm.tls.ca-file": ca,
        "distributed.comm.tls.client.cert": cert,
        "distributed.comm.tls.client.key": key,
    }
    with dask.config.set(tls):
        client = connect(cluster.scheduler_address)
    try:
        assert client.submit(abs, -3).result() == 3
    finally:
        client.close()


@pytest.mark.parametrize("case", ["no-ca", "wrong-ca", "plain-tcp"])
def test_refused_connections_are_one_line(cluster, pki, data, tmp_path, capsys, case):
    address = cluster.scheduler_address
    extra: list[str] = []
    if case == "wrong-ca":
        extra = _tls(pki["other"])
    elif case == "plain-tcp":
        address = address.replace("tls://", "tcp://")
    store = tmp_path / "s.db"
    argv = ["bench", str(data), *BENCH, "--scheduler", address, *extra, "--store", str(store)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("lostmetric bench: error:") and "\n" not in err
    assert address in err
    assert not store.exists()


def test_remote_plain_tcp_warns(monkeypatch):
    with pytest.warns(InputWarning, match="anyone who can reach"):
        with pytest.raises(InputError, match="cannot reach"):
            connect("tcp://192.0.2.1:8786", timeout=0.5)  # TEST-NET-1: never routed


def test_missing_certificate_file_refused_at_parse(tmp_path, capsys, data):
    missing = str(tmp_path / "nope.pem")
    argv = ["bench", str(data), "--scheduler", "tls://127.0.0.1:1", "--tls-ca-file", missing]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "--tls-ca-file" in err and missing in err and "\n" not in err
    assert os.listdir(tmp_path) == []
