"""A site's certificates and users: a CA, server certificates and client certificates
(ECDSA P-256, with the `cryptography` library), and a Zenoh users file with random passwords.

Private keys, the users file and password files are written mode 600 and never overwritten:
an existing CA in the folder is reused, so clients can be added later.
"""
from __future__ import annotations

import datetime
import ipaddress
import os
import secrets

CA_DAYS = 3650
LEAF_DAYS = 825          # the longest leaf lifetime common TLS clients accept


class CertsError(ValueError):
    """A request that cannot be carried out; the message names the file or the name."""


def _write_new(path: str, data: bytes, private: bool) -> None:
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL
    try:
        fd = os.open(path, flags, 0o600 if private else 0o644)
    except FileExistsError:
        raise CertsError(f"{path}: exists (not overwritten; remove it or choose another folder)") from None
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    if private:
        os.chmod(path, 0o600)            # whatever the umask


def _key():
    from cryptography.hazmat.primitives.asymmetric import ec
    return ec.generate_private_key(ec.SECP256R1())


def _key_pem(key) -> bytes:
    from cryptography.hazmat.primitives import serialization
    return key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                             serialization.NoEncryption())


def _cert_pem(cert) -> bytes:
    from cryptography.hazmat.primitives import serialization
    return cert.public_bytes(serialization.Encoding.PEM)


def _name(cn: str):
    from cryptography import x509
    from cryptography.x509.oid import NameOID
    return x509.Name([x509.NameAttribute(NameOID.ORGANIZATION_NAME, "udoftt site"),
                      x509.NameAttribute(NameOID.COMMON_NAME, cn)])


def _now():
    return datetime.datetime.now(datetime.timezone.utc)


def load_or_make_ca(folder: str):
    """(key, cert) of the folder's CA, made if absent."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization

    cert_path, key_path = os.path.join(folder, "ca.pem"), os.path.join(folder, "ca-key.pem")
    if os.path.exists(cert_path) and os.path.exists(key_path):
        with open(key_path, "rb") as f:
            key = serialization.load_pem_private_key(f.read(), password=None)
        with open(cert_path, "rb") as f:
            cert = x509.load_pem_x509_certificate(f.read())
        return key, cert, False
    key = _key()
    now = _now()
    cert = (x509.CertificateBuilder().subject_name(_name("udoftt CA")).issuer_name(_name("udoftt CA"))
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(now - datetime.timedelta(minutes=5))
            .not_valid_after(now + datetime.timedelta(days=CA_DAYS))
            .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
            .add_extension(x509.KeyUsage(digital_signature=True, key_cert_sign=True, crl_sign=True,
                                         content_commitment=False, key_encipherment=False,
                                         data_encipherment=False, key_agreement=False,
                                         encipher_only=False, decipher_only=False), critical=True)
            .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
            .sign(key, hashes.SHA256()))
    _write_new(key_path, _key_pem(key), private=True)
    _write_new(cert_path, _cert_pem(cert), private=False)
    return key, cert, True


def _san(names):
    from cryptography import x509
    out = []
    for n in names:
        try:
            out.append(x509.IPAddress(ipaddress.ip_address(n)))
        except ValueError:
            out.append(x509.DNSName(n))
    return x509.SubjectAlternativeName(out)


def make_leaf(folder: str, ca, stem: str, cn: str, names, server: bool) -> tuple[str, str]:
    """A certificate signed by the CA, CN = the identity `cn`: for a server (SAN = names, which
    clients check; also usable as a client when the server connects to a router) or a client.
    (cert path, key path)"""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes
    from cryptography.x509.oid import ExtendedKeyUsageOID

    ca_key, ca_cert = ca
    key = _key()
    now = _now()
    usages = [ExtendedKeyUsageOID.CLIENT_AUTH] + ([ExtendedKeyUsageOID.SERVER_AUTH] if server else [])
    cert = (x509.CertificateBuilder().subject_name(_name(cn)).issuer_name(ca_cert.subject)
            .public_key(key.public_key()).serial_number(x509.random_serial_number())
            .not_valid_before(now - datetime.timedelta(minutes=5))
            .not_valid_after(now + datetime.timedelta(days=LEAF_DAYS))
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .add_extension(_san(names), critical=False)
            .add_extension(x509.ExtendedKeyUsage(usages), critical=False)
            .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()),
                           critical=False)
            .sign(ca_key, hashes.SHA256()))
    cert_path, key_path = os.path.join(folder, f"{stem}.pem"), os.path.join(folder, f"{stem}-key.pem")
    _write_new(key_path, _key_pem(key), private=True)
    _write_new(cert_path, _cert_pem(cert), private=False)
    return cert_path, key_path


def add_users(folder: str, users) -> list[str]:
    """Append users with random passwords to the folder's users.txt (mode 600) and write each
    password to password-<user>.txt (mode 600), for --password-file. Paths written."""
    path = os.path.join(folder, "users.txt")
    known = set()
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            known = {line.split(":", 1)[0] for line in f if ":" in line}
    written = []
    for u in users:
        if u in known:
            raise CertsError(f"{path}: user {u!r} exists already")
    for u in users:
        pw = secrets.token_urlsafe(18)
        pw_path = os.path.join(folder, f"password-{u}.txt")
        _write_new(pw_path, (pw + "\n").encode(), private=True)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o600)
        with os.fdopen(fd, "a", encoding="utf-8") as f:
            f.write(f"{u}:{pw}\n")
        os.chmod(path, 0o600)
        written.append(pw_path)
    if users:
        written.insert(0, path)
    return written
