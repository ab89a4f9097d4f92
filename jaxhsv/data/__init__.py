"""Aerodynamic databases: sampling designs, sharded resumable generation, file I/O.

See docs/data.md. ``Design``/``table1`` (design.py), ``generate``/``generate_to_file``
(generate.py), ``save_database``/``load_database`` (io.py).
"""

from .design import Design as Design, Variable as Variable, table1 as table1
from .generate import (
    GenerationReport as GenerationReport,
    generate as generate,
    generate_to_file as generate_to_file,
    output_fields as output_fields,
    reference_quantities as reference_quantities,
)
from .io import (
    Database as Database,
    DatabaseError as DatabaseError,
    load_database as load_database,
    save_database as save_database,
)


__all__ = [
    "Design",
    "Variable",
    "table1",
    "GenerationReport",
    "generate",
    "generate_to_file",
    "output_fields",
    "reference_quantities",
    "Database",
    "DatabaseError",
    "load_database",
    "save_database",
]
