"""Zips a directory into an archive with fixed timestamps and order, so that the same
inputs give the same bytes (an FMU or SSP rebuilt from unchanged sources is unchanged)."""

import os
import sys
import zipfile


def zipdir(src: str, dest: str) -> None:
    tmp = dest + ".tmp"
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for dirpath, dirnames, filenames in os.walk(src):
            dirnames.sort()
            for name in sorted(filenames):
                path = os.path.join(dirpath, name)
                arc = os.path.relpath(path, src)
                info = zipfile.ZipInfo(arc, date_time=(2024, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                with open(path, "rb") as f:
                    z.writestr(info, f.read())
    os.replace(tmp, dest)


if __name__ == "__main__":
    zipdir(sys.argv[1], sys.argv[2])
