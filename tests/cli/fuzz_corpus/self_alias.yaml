script: &a [*a]
