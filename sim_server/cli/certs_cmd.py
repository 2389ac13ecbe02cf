"""`udoftt certs`: a site's CA, server and client certificates and users (docs/remote-operation.md)."""
from __future__ import annotations

import os


def add_parser(sub) -> None:
    p = sub.add_parser("certs", help="make a CA, server and client certificates and users",
                       description="Make (or reuse) a CA in DIR, then server certificates for "
                       "the names and addresses their clients connect to, client certificates "
                       "(CN = the identity named in a roles file) and users with random "
                       "passwords (users.txt and password-USER.txt). Keys, users.txt and "
                       "password files are mode 600; nothing is overwritten.")
    p.add_argument("dir", help="folder for the files (made if absent)")
    p.add_argument("--server", action="append", default=[], metavar="STEM=NAME[,NAME...]",
                   help="a server certificate STEM.pem for these DNS names / IP addresses "
                   "(its common name is STEM, the name a roles file gives it under "
                   "[certificates]), e.g. router=router.lab,192.0.2.10; repeatable")
    p.add_argument("--client", action="append", default=[], metavar="CN",
                   help="a client certificate client-CN.pem with this common name; repeatable")
    p.add_argument("--user", action="append", default=[], metavar="NAME",
                   help="a user with a random password; repeatable")
    p.set_defaults(func=certs)


def certs(args) -> int:
    from sim_server.access_control import IDENTITY_RE
    from sim_server.certs import CertsError, add_users, load_or_make_ca, make_leaf
    from sim_server.cli.errors import UserError

    servers = []
    for item in args.server:
        stem, sep, names = item.partition("=")
        names = [n.strip() for n in names.split(",") if n.strip()]
        if not sep or not IDENTITY_RE.match(stem) or not names:
            raise UserError(f"--server {item!r}: expected STEM=NAME[,NAME...] "
                            "(e.g. router=router.lab,192.0.2.10)")
        servers.append((stem, names))
    for opt, names in (("--client", args.client), ("--user", args.user)):
        for n in names:
            if not IDENTITY_RE.match(n):
                raise UserError(f"{opt} {n!r}: expected 1-64 letters, digits or _.:@+-")
    if not (servers or args.client or args.user) and os.path.exists(os.path.join(args.dir, "ca.pem")):
        raise UserError(f"{args.dir}: has a CA already; say what to add (--server, --client, --user)")
    try:
        os.makedirs(args.dir, exist_ok=True)
        key, cert, made = load_or_make_ca(args.dir)
        print(f"{'made' if made else 'using'} CA {os.path.join(args.dir, 'ca.pem')}")
        for stem, names in servers:
            c, k = make_leaf(args.dir, (key, cert), stem, stem, names, server=True)
            print(f"server {c} (key {k}) for {', '.join(names)}")
        for cn in args.client:
            c, k = make_leaf(args.dir, (key, cert), f"client-{cn}", cn, [cn], server=False)
            print(f"client {c} (key {k}), CN {cn}")
        for path in add_users(args.dir, args.user):
            print(f"wrote {path}")
    except CertsError as e:
        raise UserError(str(e)) from None
    except OSError as e:
        raise UserError(f"{args.dir}: {e.strerror}", 3) from None
    return 0
