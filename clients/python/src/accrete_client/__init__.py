"""Python client for the accrete sweep service (``accrete serve``).

>>> from accrete_client import Client
>>> c = Client("http://127.0.0.1:8080")
>>> sweep = c.submit(preset="study-v20-b0", axes={"v": [10, 20, 30], "b": [0, 0.4, 0.8]},
...                  particles=1000, t_end=0.05)
>>> c.wait(sweep["id"])
>>> df = c.outcomes(sweep["id"], x="v", y="b")
"""

from .client import Client
from .errors import AccreteError
from .palette import CLASS_COLOURS, PALETTE, class_colour

__all__ = ["Client", "AccreteError", "CLASS_COLOURS", "PALETTE", "class_colour"]
__version__ = "0.1.0"
