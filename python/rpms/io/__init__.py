"""Files: road-profile formats (ERD, CSV, OpenCRG), configuration tables and atomic writes.
"""

from rpms._lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "profile_set": ('ProfileSet',),
    "profiles": ('read_profile', 'write_profile'),
}, globals())
