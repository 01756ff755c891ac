"""Comparison of a measured with a true profile, roughness indices (IRI, MRI), the certification correlation and the power spectral density.
"""

from rpms._lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "comparison": ('Comparison', 'compare', 'transfer_function'),
    "roughness": ('IriResult', 'MriResult', 'iri', 'iri_filter', 'mri'),
    "correlation": ('certification_correlation',),
}, globals())
