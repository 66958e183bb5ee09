"""What every layer shares: the errors users see, strict config models, reading shared files."""
