"""A small certificate authority for the secure zenoh link (`a1studio certs init|add`).

A certificate folder holds the CA (``ca.pem``, ``ca.key``) and one certificate
and key per holder (``NAME.pem``, ``NAME.key``; keys are PKCS#8 PEM, mode
0600). `init_certs` makes the CA and the holders ``bridge`` and ``router``
(the robot side: they listen), ``operator`` and ``viewer``; `add_cert` adds
more operators or viewers.

Zenoh's access control matches a peer by its certificate's common name, so
the common name IS the role (`ROLES`); the holder's own name is the
organizational unit. A new operator therefore needs no change on the robot:
any certificate of this CA with common name ``operator`` may drive. The
listening holders (``bridge``, ``router``) carry the host names and addresses
they are reached at as subject alternative names (``localhost`` and
``127.0.0.1`` always, plus `--host`), which a connecting peer verifies.

Keys are ECDSA P-256 from the `cryptography` package. The folder given to the
robot needs ``ca.pem`` and its own certificate and key only: keep ``ca.key``
(which issues certificates) on the machine that runs `certs add`.
"""

from __future__ import annotations

import datetime
import ipaddress
import os
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from a1studio.link.config import TlsConfig

ROLES = ("bridge", "router", "operator", "viewer")
HOLDER_ROLES = ("operator", "viewer")  # what `certs add` issues
LISTENING_ROLES = ("bridge", "router")
DEFAULT_HOSTS = ("localhost", "127.0.0.1")
CA_DAYS = 3650
CERT_DAYS = 825
ORGANIZATION = "a1studio"


@dataclass(frozen=True)
class Holder:
    """One certificate in a folder: its file name, role (the common name) and files."""

    name: str
    role: str
    cert_path: Path
    key_path: Path


def _check_name(name: str) -> None:
    if not name or not all(c.isalnum() or c in "-_." for c in name) or name.startswith(".") or name == "ca":
        raise ValueError(f"certificate name: expected letters, digits, - _ . (not 'ca'), got {name!r}")


def _write_key(path: Path, key: ec.EllipticCurvePrivateKey) -> None:
    data = key.private_bytes(
        serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()
    )
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(data)


def _write_cert(path: Path, cert: x509.Certificate) -> None:
    with open(path, "xb") as f:
        f.write(cert.public_bytes(serialization.Encoding.PEM))


def _san(hosts: tuple[str, ...]) -> x509.SubjectAlternativeName:
    names: list[x509.GeneralName] = []
    for host in dict.fromkeys(hosts):  # keep order, drop repeats
        try:
            names.append(x509.IPAddress(ipaddress.ip_address(host)))
        except ValueError:
            names.append(x509.DNSName(host))
    return x509.SubjectAlternativeName(names)


def _load_ca(folder: Path) -> tuple[x509.Certificate, ec.EllipticCurvePrivateKey]:
    ca_cert = x509.load_pem_x509_certificate((folder / "ca.pem").read_bytes())
    ca_key = serialization.load_pem_private_key((folder / "ca.key").read_bytes(), password=None)
    if not isinstance(ca_key, ec.EllipticCurvePrivateKey):
        raise ValueError(f"{folder / 'ca.key'}: expected an EC key")
    return ca_cert, ca_key


def _issue(folder: Path, name: str, role: str, hosts: tuple[str, ...], now: datetime.datetime) -> Holder:
    _check_name(name)
    if role not in ROLES:
        raise ValueError(f"--role: expected one of {', '.join(ROLES)}, got {role!r}")
    cert_path, key_path = folder / f"{name}.pem", folder / f"{name}.key"
    if cert_path.exists() or key_path.exists():
        raise ValueError(f"{cert_path}: a certificate named {name!r} exists already")
    ca_cert, ca_key = _load_ca(folder)
    key = ec.generate_private_key(ec.SECP256R1())
    subject = x509.Name(
        [
            x509.NameAttribute(NameOID.ORGANIZATION_NAME, ORGANIZATION),
            x509.NameAttribute(NameOID.ORGANIZATIONAL_UNIT_NAME, name),
            x509.NameAttribute(NameOID.COMMON_NAME, role),
        ]
    )
    builder = (
        x509.CertificateBuilder()
        .subject_name(subject)
        .issuer_name(ca_cert.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=CERT_DAYS))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=True,
                content_commitment=False,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                key_cert_sign=False,
                crl_sign=False,
                encipher_only=False,
                decipher_only=False,
            ),
            critical=True,
        )
        .add_extension(
            x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]), critical=False
        )
        .add_extension(_san(DEFAULT_HOSTS + hosts if role in LISTENING_ROLES else (f"{name}.{role}",)), critical=False)
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()), critical=False)
    )
    cert = builder.sign(ca_key, hashes.SHA256())
    _write_key(key_path, key)
    _write_cert(cert_path, cert)
    return Holder(name, role, cert_path, key_path)


def init_certs(folder: Path, hosts: tuple[str, ...] = ()) -> list[Holder]:
    """Create `folder` with a new CA and the holders bridge, router, operator and viewer; `hosts`: extra names or
    addresses the bridge and router are reached at. Refuses a folder that has a CA already."""
    folder.mkdir(parents=True, exist_ok=True)
    if (folder / "ca.pem").exists() or (folder / "ca.key").exists():
        raise ValueError(f"{folder}: holds a CA already (add holders with `a1studio certs add`)")
    now = datetime.datetime.now(datetime.UTC)
    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca_name = x509.Name(
        [
            x509.NameAttribute(NameOID.ORGANIZATION_NAME, ORGANIZATION),
            x509.NameAttribute(NameOID.COMMON_NAME, "a1studio link CA"),
        ]
    )
    ca = (
        x509.CertificateBuilder()
        .subject_name(ca_name)
        .issuer_name(ca_name)
        .public_key(ca_key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=CA_DAYS))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=False,
                content_commitment=False,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                key_cert_sign=True,
                crl_sign=True,
                encipher_only=False,
                decipher_only=False,
            ),
            critical=True,
        )
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(ca_key.public_key()), critical=False)
        .sign(ca_key, hashes.SHA256())
    )
    _write_key(folder / "ca.key", ca_key)
    _write_cert(folder / "ca.pem", ca)
    return [_issue(folder, role, role, hosts, now) for role in ROLES]


def add_cert(folder: Path, name: str, role: str, hosts: tuple[str, ...] = ()) -> Holder:
    """Issue one more certificate `name` with `role` (operator or viewer; bridge or router for another robot-side
    host, reached at `hosts`) from the CA in `folder`."""
    if not (folder / "ca.key").exists():
        raise ValueError(f"{folder}: no CA here (create one with `a1studio certs init {folder}`)")
    return _issue(folder, name, role, hosts, datetime.datetime.now(datetime.UTC))


def holder(folder: Path, name: str) -> Holder:
    """The certificate `name` in `folder`, with its role read from the certificate (ValueError if unusable)."""
    _check_name(name)
    cert_path, key_path = folder / f"{name}.pem", folder / f"{name}.key"
    for path in (folder / "ca.pem", cert_path, key_path):
        if not path.is_file():
            raise ValueError(f"--secure {folder} --as {name}: {path} is missing (a1studio certs init / add)")
    cert = x509.load_pem_x509_certificate(cert_path.read_bytes())
    names = cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)
    role = str(names[0].value) if names else ""
    if role not in ROLES:
        raise ValueError(f"{cert_path}: common name {role!r} is not a role ({', '.join(ROLES)})")
    return Holder(name, role, cert_path, key_path)


def tls_config(folder: Path, name: str) -> TlsConfig:
    """The mutual-TLS settings of a session that shows certificate `name` of `folder`."""
    h = holder(folder, name)
    return TlsConfig(root_ca_path=folder / "ca.pem", cert_path=h.cert_path, key_path=h.key_path, role=h.role)
