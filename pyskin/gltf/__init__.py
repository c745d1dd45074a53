"""glTF 2.0 reading and writing (issue #10): load_gltf_arrays returns Model.from_arrays'
keyword arguments plus clips and base colour; save_gltf writes a model and its clips."""
from .reader import FROM_ARRAYS_KEYS, load_gltf_arrays

__all__ = ["FROM_ARRAYS_KEYS", "load_gltf_arrays"]
