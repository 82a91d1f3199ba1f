"""Map encoding and decoding: image files in and out, normal/height/albedo codecs."""
