timeline: {at: 0}
