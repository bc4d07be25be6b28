"""The HTTP service: FastAPI app, routers under /api/v1, authentication, the live stream."""
