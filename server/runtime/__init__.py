"""Session actors: one asyncio task per live session driving the interpreter."""
